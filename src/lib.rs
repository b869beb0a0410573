//! The `rio` command's library: the radar-inertial simulator and running the estimator.

pub mod eval;
pub mod fly;
pub mod live;
pub mod mavlink;
pub mod montecarlo;
pub mod report;
pub mod run;
pub mod sim;
