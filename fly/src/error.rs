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
    /// One setting outside its range: what it must be, and its value.
    #[error("{}{setting} must be {expected}, got {value}", prefix(section))]
    OutOfRange {
        /// The settings group.
        section: &'static str,
        /// The setting.
        setting: &'static str,
        /// Its range, in words.
        expected: String,
        /// Its value (for a vector setting, the offending component).
        value: f64,
    },
    /// A `[min, max]` setting that is not an ordered range within its bounds.
    #[error("{}{setting} must be {expected}, got [{low}, {high}]", prefix(section))]
    BadInterval {
        /// The settings group.
        section: &'static str,
        /// The setting.
        setting: &'static str,
        /// What the range must be, in words.
        expected: String,
        /// Its first value.
        low: f64,
        /// Its second value.
        high: f64,
    },
    /// Settings that are each possible but not together: the rule they break, which names them.
    #[error("{}{rule}", prefix(section))]
    Inconsistent {
        /// The settings group.
        section: &'static str,
        /// The rule, naming the settings.
        rule: &'static str,
    },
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
    /// The mission pattern's settings.
    #[error(transparent)]
    Mission(#[from] SimConfigError),
    /// No smooth setpoint trajectory goes through the mission's waypoints.
    #[error(transparent)]
    Trajectory(#[from] TrajectoryError),
}

fn prefix(section: &str) -> String {
    if section.is_empty() {
        String::new()
    } else {
        format!("{section}: ")
    }
}

/// The checks of one settings group, each giving its [`FlyConfigError`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Section(pub &'static str);

impl Section {
    /// `setting` (at `value`) must be `expected`; `ok` says whether it is.
    pub(crate) fn check(
        self,
        ok: bool,
        setting: &'static str,
        expected: impl Into<String>,
        value: f64,
    ) -> Result<(), FlyConfigError> {
        match ok {
            true => Ok(()),
            false => Err(FlyConfigError::OutOfRange { section: self.0, setting, expected: expected.into(), value }),
        }
    }

    /// The `[min, max]` setting must be `expected`; `ok` says whether it is.
    pub(crate) fn check_interval(
        self,
        ok: bool,
        setting: &'static str,
        expected: impl Into<String>,
        [low, high]: [f64; 2],
    ) -> Result<(), FlyConfigError> {
        match ok {
            true => Ok(()),
            false => {
                Err(FlyConfigError::BadInterval { section: self.0, setting, expected: expected.into(), low, high })
            }
        }
    }

    /// The settings must keep `rule`; `ok` says whether they do.
    pub(crate) fn check_rule(self, ok: bool, rule: &'static str) -> Result<(), FlyConfigError> {
        match ok {
            true => Ok(()),
            false => Err(FlyConfigError::Inconsistent { section: self.0, rule }),
        }
    }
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
