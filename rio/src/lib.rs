//! rio: radar-inertial odometry on the eskf framework.
//!
//! The radar plug-in set of Michalczyk, Scheiber, Jung and Weiss (2023): Doppler
//! ego-velocity, trail-distance and landmark-distance measurement models,
//! point preprocessing, Doppler unwrapping and RANSAC, association, and the
//! estimator that runs them per scan. docs/rio.md has the maths.
pub mod config;
pub mod doppler;
pub mod estimator;
pub mod matching;
pub mod models;
pub mod online;
pub mod preprocess;
pub mod stages;
pub mod trails;

pub use config::{Ablation, RioConfig};
pub use estimator::{EstimatorWarning, RioEstimator, ScanReport};
pub use online::{Estimate, OnlineEstimator, Output};
