//! The sensor models, readers and formats: every integration test of the crate in one binary, so the build compiles and
//! links the crate's dependencies into one test executable instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>::`.

mod common;
mod dataset_dir;
mod fuzz_inputs;
mod imu_initialization;
mod imu_integrate_back;
mod imu_noise_consistency;
mod imu_process_model;
mod imu_rest;
mod imu_transition;
mod mcap_format;
mod mcap_interop;
mod ros2_bag;
mod ros_containers;
mod text_formats;
mod ti_recording;
mod ti_uart;
mod trajectory_consistency;
mod trajectory_noisy;
