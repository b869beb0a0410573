//! The two kinds of model a filter is built from.
//!
//! Models speak nalgebra (small fixed-size geometry and Jacobians); the
//! covariance speaks faer. The framework converts between them once per call.

mod linearization;
mod measurement;
mod process;

pub use linearization::{BlockJacobian, Linearization, Noise};
pub use measurement::MeasurementModel;
pub use process::{ProcessModel, Transition};
