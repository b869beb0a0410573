//! The estimator's behaviour, models and stages: every integration test of the crate in one binary, so the build compiles and
//! links the crate's dependencies into one test executable instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>::`.

mod calibration_consumer_imu;
mod calibration_convergence;
mod calibration_rerun;
mod corridor_barometer;
mod doppler_lockout;
mod doppler_ransac;
mod doppler_unwrap;
mod estimator_flight_a;
mod estimator_robustness;
mod learnt_radar_noise;
mod models_barometer;
mod models_doppler;
mod models_ego_velocity;
mod models_landmark_distance;
mod models_landmark_init;
mod models_point_noise;
mod models_radar_geometry;
mod models_support;
mod models_trail_distance;
mod noise_free_exactness;
mod online_estimator;
mod radar_time_offset;
mod rest_start_noisy_imu;
mod stages_barometer;
mod stages_zero_velocity;
mod wide_field_of_view;
