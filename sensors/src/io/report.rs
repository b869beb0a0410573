//! What a reader noticed but did not treat as an error: counters and structured warnings.
//! Library code never prints them; callers decide.

use eskf::Time;

/// How many individual warnings of one kind are kept; the counters keep counting after that.
pub const MAX_WARNINGS_PER_KIND: usize = 20;

/// Pushes `w` onto `warnings` unless `MAX_WARNINGS_PER_KIND` of its kind (counted in
/// `kept`) are there already: a report keeps the first of each kind, its counters the rest.
pub(crate) fn keep_capped<W>(warnings: &mut Vec<W>, kept: &mut usize, w: W) {
    if *kept < MAX_WARNINGS_PER_KIND {
        *kept += 1;
        warnings.push(w);
    }
}

/// A structured warning.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// Records arrived out of time order and were reordered within the window.
    Reordered { stream: &'static str, time: Time, late_s: f64 },
    /// A record with the same time as the previous one of its stream was dropped.
    DuplicateDropped { stream: &'static str, time: Time },
    /// Points with a NaN or infinite coordinate or Doppler were skipped.
    NonFinitePointsSkipped { time: Time, count: usize },
    /// The mean |accel| over the first samples is near 1: the accelerometer is probably in g.
    AccelLooksLikeG { mean_norm: f64, samples: usize },
    /// |gyro| stayed above the threshold: the gyroscope is probably in deg/s.
    GyroLooksLikeDegrees { time: Time, norm: f64, consecutive: usize },
    /// How scan times were chosen when not given explicitly (e.g. header stamps are zero).
    StampSourceChosen { topic: String, source: String, reason: String },
    /// Which trigger trigger-timed clouds belong to (`TriggerFrame::Auto`), and why.
    TriggerFrameChosen { topic: String, frame: String, reason: String },
    /// A point cloud arrived with no new trigger message before it; its record time was used.
    MissingTrigger { topic: String, time: Time },
    /// Anything else worth telling, with where it was seen.
    Note(String),
}

impl Warning {
    fn kind_index(&self) -> usize {
        match self {
            Warning::Reordered { .. } => 0,
            Warning::DuplicateDropped { .. } => 1,
            Warning::NonFinitePointsSkipped { .. } => 2,
            Warning::AccelLooksLikeG { .. } => 3,
            Warning::GyroLooksLikeDegrees { .. } => 4,
            Warning::StampSourceChosen { .. } => 5,
            Warning::MissingTrigger { .. } => 6,
            Warning::Note(_) => 7,
            Warning::TriggerFrameChosen { .. } => 8,
        }
    }
}

/// Counters and warnings of one read, available from the reader at any time.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadReport {
    pub imu_samples: u64,
    pub radar_scans: u64,
    pub radar_points: u64,
    pub ground_truth_poses: u64,
    pub baro_samples: u64,
    /// Records that arrived earlier than a newer one and were put back in order.
    pub reordered: u64,
    /// Records dropped because their time equals the previous one of the same stream.
    pub duplicates_dropped: u64,
    /// Radar points skipped for a NaN or infinite value.
    pub non_finite_points_skipped: u64,
    /// Point clouds skipped because the trigger of their frame is not in the recording (the
    /// first cloud with `TriggerFrame::Previous`).
    pub scans_without_trigger: u64,
    /// Point clouds timed by a trigger topic (`StampSource::Trigger`, chosen or given).
    pub scans_trigger_timed: u64,
    /// Messages on topics that are not read (bags and MCAP files).
    pub messages_ignored: u64,
    pub warnings: Vec<Warning>,
    kept: [usize; 9],
}

impl ReadReport {
    /// Keeps the warning unless `MAX_WARNINGS_PER_KIND` of its kind are already kept.
    pub fn warn(&mut self, w: Warning) {
        let k = w.kind_index();
        keep_capped(&mut self.warnings, &mut self.kept[k], w);
    }
}
