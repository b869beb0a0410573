//! What can go wrong when simulating or writing a simulation.

use sensors::io::WriteError;

/// Why a simulation cannot be made or written.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A setting is out of range, or the flight it describes cannot be flown.
    #[error("invalid simulator config: {0}")]
    Config(#[from] SimConfigError),
    /// The TOML does not parse (or has unknown keys).
    #[error("cannot parse simulator config: {0}")]
    Parse(#[from] toml::de::Error),
    /// The config file cannot be read.
    #[error("cannot read simulator config {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why it cannot be read.
        source: std::io::Error,
    },
    /// The dataset, bag or MCAP file cannot be written.
    #[error(transparent)]
    Write(#[from] WriteError),
}

/// A simulator setting out of range. `section` is the settings table the setting is in
/// (`radar`, `mission`, `random flight`, ...; empty for the top-level settings).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SimConfigError {
    /// One setting outside its range: what it must be, and its value.
    #[error("{}{setting} must be {expected}, got {value}", prefix(section))]
    OutOfRange {
        /// The settings table.
        section: &'static str,
        /// The setting.
        setting: &'static str,
        /// Its range, in words (e.g. `in (0, 1000]`, `non-negative`).
        expected: String,
        /// Its value (for a vector setting, the offending component).
        value: f64,
    },
    /// A `[low, high]` setting that is not an ordered range within its bounds.
    #[error("{}{setting} must be {expected}, got [{low}, {high}]", prefix(section))]
    BadInterval {
        /// The settings table.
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
        /// The settings table.
        section: &'static str,
        /// The rule, naming the settings.
        rule: &'static str,
    },
    /// The flight the settings describe cannot be flown.
    #[error(transparent)]
    Flight(#[from] TrajectoryError),
}

fn prefix(section: &str) -> String {
    if section.is_empty() {
        String::new()
    } else {
        format!("{section}: ")
    }
}

/// The checks of one settings table, each giving its [`SimConfigError`].
#[derive(Clone, Copy, Debug)]
pub struct Section(pub &'static str);

impl Section {
    /// `setting` (at `value`) must be `expected`; `ok` says whether it is.
    pub fn check(
        self,
        ok: bool,
        setting: &'static str,
        expected: impl Into<String>,
        value: f64,
    ) -> Result<(), SimConfigError> {
        match ok {
            true => Ok(()),
            false => Err(SimConfigError::OutOfRange { section: self.0, setting, expected: expected.into(), value }),
        }
    }

    /// The `[low, high]` setting must be `expected`; `ok` says whether it is.
    pub fn check_interval(
        self,
        ok: bool,
        setting: &'static str,
        expected: impl Into<String>,
        [low, high]: [f64; 2],
    ) -> Result<(), SimConfigError> {
        match ok {
            true => Ok(()),
            false => {
                Err(SimConfigError::BadInterval { section: self.0, setting, expected: expected.into(), low, high })
            }
        }
    }

    /// The settings must keep `rule`; `ok` says whether they do.
    pub fn check_rule(self, ok: bool, rule: &'static str) -> Result<(), SimConfigError> {
        match ok {
            true => Ok(()),
            false => Err(SimConfigError::Inconsistent { section: self.0, rule }),
        }
    }
}

/// Why no smooth flight goes through the waypoints ([`FlatTrajectory::through`](crate::FlatTrajectory::through)).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// Fewer than two waypoints.
    #[error("a flight needs at least two waypoints, got {count}")]
    TooFewWaypoints {
        /// Waypoints given.
        count: usize,
    },
    /// A waypoint with a NaN or infinite coordinate or yaw.
    #[error("waypoints must be finite: waypoint {index} is not")]
    NonFiniteWaypoint {
        /// Its index.
        index: usize,
    },
    /// A segment timing setting that is not positive, or a negative rest.
    #[error("segment timing must be positive and the rest duration non-negative: {setting} is {value}")]
    BadTiming {
        /// `rest` or the [`SegmentTiming`](crate::SegmentTiming) field.
        setting: &'static str,
        /// Its value.
        value: f64,
    },
    /// The fitted flight accelerates harder than the flatness map is used for.
    #[error(
        "the flight accelerates at {acceleration:.2} m/s^2 (limit {limit}): fly slower or space waypoints more evenly"
    )]
    TooMuchAcceleration {
        /// The flight's largest acceleration, m/s^2.
        acceleration: f64,
        /// The limit, m/s^2.
        limit: f64,
    },
}
