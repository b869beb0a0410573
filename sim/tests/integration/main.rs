//! The simulator's flights, radar and datasets: every integration test of the crate in one binary, so the build compiles and
//! links the crate's dependencies into one test executable instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>::`.

mod sim_dataset;
mod sim_mission;
mod sim_radar;
