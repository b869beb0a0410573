//! What can go wrong in `rio fly`: a setting out of range ([`FlyConfigError`]), or a
//! failure while flying ([`FlyError`]). Losing the vehicle is not an error but an
//! [`Outcome`](crate::Outcome).

use rio_sim::scenario::{MAX_HORIZONTAL_STEP_M, MAX_VERTICAL_STEP_M};
use rio_sim::{SimConfigError, SimError, TrajectoryError};

/// A closed-loop setting out of range. `section` is the settings group (`gains`,
/// `faults`, `quadrotor`, `landing`; empty for the top-level settings of
/// [`FlyConfig`](crate::FlyConfig)).
#[derive(Debug, thiserror::Error)]
pub enum FlyConfigError {
    /// The rotor layout gives no invertible mixer.
    #[error("quadrotor: the mixer is singular")]
    SingularMixer,
    /// The mission pattern has no waypoint.
    #[error("mission: no waypoints")]
    NoWaypoints,
    /// Two consecutive waypoints further apart than the paper's limits (section V-B).
    #[error(
        "waypoints {from} -> {to}: step of {horizontal_m:.3} m horizontally, {vertical_m:.3} m vertically \
         (limits {MAX_HORIZONTAL_STEP_M} m, {MAX_VERTICAL_STEP_M} m)"
    )]
    WaypointStep {
        /// Index of the first waypoint.
        from: usize,
        /// Index of the second.
        to: usize,
        /// Horizontal distance, m.
        horizontal_m: f64,
        /// Vertical distance, m.
        vertical_m: f64,
    },
    /// The simulator's settings (world, radar, IMU, mission pattern).
    #[error(transparent)]
    Sim(#[from] SimError),
    /// A setting out of range (quadrotor, gains, mission pattern, landing), checked as
    /// the simulator checks its own (rio_sim::error::Section).
    #[error(transparent)]
    Mission(#[from] SimConfigError),
    /// No smooth setpoint trajectory goes through the mission's waypoints.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

/// Why a flight (or its metrics) could not be made.
#[derive(Debug, thiserror::Error)]
pub enum FlyError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] FlyConfigError),
    /// The estimator failed.
    #[error("estimator: {0}")]
    Estimator(#[from] eskf::FilterError),
    /// Take-off came before the estimator had started (no rest found in time).
    #[error("the estimator did not start before take-off")]
    NotStarted,
    /// The estimate cannot be evaluated against the truth (e.g. the estimator never produced one).
    #[error("evaluation: {0}")]
    Evaluation(#[from] rio_eval::EvalError),
}

impl FlyError {
    /// The settings are the user's to fix, rather than the flight failing.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, FlyError::Config(_))
    }
}
