//! The framework's invariants against dense references: every integration test of the crate in one binary, so the build compiles and
//! links the crate's dependencies into one test executable instead of one per file.
//! Run one file's tests with `cargo test --test integration <module>::`.

mod covariance_vs_dense;
mod gating;
mod held_directions;
mod jacobian_checker;
mod observability_constraint;
mod observability_planar_slam;
mod state_layout;
mod support;
