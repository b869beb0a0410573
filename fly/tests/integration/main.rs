//! Closed-loop flight: every integration test of the crate in one binary, so the build compiles and
//! links the crate's dependencies into one test executable instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>::`.

mod fly_closed_loop;
mod fly_control;
