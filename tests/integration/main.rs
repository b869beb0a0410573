//! The `rio` command, the examples' plug-ins and the real recordings: every integration test of the crate in one binary, so the build compiles and
//! links the crate's dependencies into one test executable instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>::`.

// The examples' plug-ins, at the crate root as in their own examples (they name each other
// through `crate::`).
#[path = "../../examples/mocap_imu/marker_position.rs"]
mod marker_position;
#[path = "../../examples/planar_radar/planar_doppler.rs"]
mod planar_doppler;
#[path = "../../examples/planar_radar/planar_doppler_stage.rs"]
mod planar_doppler_stage;

mod cli_errors;
mod cli_eval;
mod cli_run;
mod cli_third_party;
mod fly_cli;
mod mocap_marker_jacobians;
mod montecarlo_cli;
mod planar_doppler_in_estimator;
mod planar_doppler_jacobians;
mod report_run;
mod ros2_bag_rosbags;
mod ti_mmwave_demo;
