//! What the estimator did with one radar scan, for logs, plots and counters.

use super::stage::StageReport;
use super::warning::EstimatorWarning;
use crate::preprocess::PointFilterCounts;
use eskf::Time;
use serde::Serialize;

/// Accepted and rejected rows of one kind of update in one scan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct UpdateCounts {
    pub accepted: usize,
    pub rejected: usize,
}

/// The record of one radar scan: the estimator's own part, and each stage's share in
/// the order the stages ran.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ScanReport {
    pub t: Time,
    pub points_in: usize,
    pub preprocess: PointFilterCounts,
    /// Clones in the state after the scan.
    pub clones: usize,
    /// The radar time offset after this scan, s (`[time_offset]`; the scan's `t` is its
    /// stamp plus the offset it was processed with).
    pub time_offset_s: f64,
    /// Its standard deviation in the filter, s (0 when not estimated).
    pub time_offset_sigma_s: f64,
    /// Axes of the extrinsic rotation held for the scan's updates, 0 to 3: the motion did
    /// not excite them (docs/rio-models.md, "Calibration axes the motion does not excite").
    pub calibration_axes_held: usize,
    pub stages: Vec<StageReport>,
    /// Wall time of preprocessing and cloning, s.
    pub preprocess_s: f64,
    /// Wall time of the stages' finishing work and the health check, s.
    pub bookkeeping_s: f64,
    /// Wall time spent on the scan, s.
    pub processing_s: f64,
    /// Things the estimator and its stages had to skip or repair (`Display` puts them in words).
    pub warnings: Vec<EstimatorWarning>,
}

impl ScanReport {
    /// The share of the stage called `name`, if it ran on this scan.
    pub fn stage(&self, name: &str) -> Option<&StageReport> {
        self.stages.iter().find(|s| s.name == name)
    }

    /// The update counts of the stage called `name` (zero if there is none).
    pub fn updates(&self, name: &str) -> UpdateCounts {
        self.stage(name).map(|s| s.updates).unwrap_or_default()
    }

    /// The first stage figure called `key` (docs/rio.md lists the built-in stages').
    pub fn value(&self, key: &str) -> Option<f64> {
        self.stages.iter().find_map(|s| s.value(key))
    }

    /// The note of the stage called `name` (e.g. why RANSAC found no ego-velocity).
    pub fn note(&self, name: &str) -> Option<&str> {
        self.stage(name).and_then(|s| s.note.as_deref())
    }

    /// Whether the processing budget skipped the stage called `name`.
    pub fn skipped(&self, name: &str) -> bool {
        self.stage(name).is_some_and(|s| s.skipped)
    }
}
