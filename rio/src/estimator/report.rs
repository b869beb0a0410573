//! What the estimator did with one radar scan, for logs, plots and counters.

use crate::doppler::unwrap::UnwrapCounts;
use crate::preprocess::PointFilterCounts;
use eskf::Time;
use serde::Serialize;

/// Accepted and rejected rows of one kind of update in one scan.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct UpdateCounts {
    pub accepted: usize,
    pub rejected: usize,
}

/// Wall time of the stages of one scan, seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct StageTimes {
    /// Preprocessing and cloning.
    pub preprocess: f64,
    /// Unwrapping, RANSAC and the Doppler update.
    pub doppler: f64,
    /// Landmark prediction, association and update.
    pub landmarks: f64,
    /// Trail prediction, association, update and bookkeeping.
    pub trails: f64,
    /// Promotion, retirement and the health check.
    pub bookkeeping: f64,
}

/// What the processing budget (`[online] scan_budget_ms`) made a scan skip.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BudgetSkips {
    /// Landmark association and update (the landmarks are kept, not retired).
    pub landmarks_skipped: bool,
    /// Trail association, update and bookkeeping (the trails are kept as they were).
    pub trails_skipped: bool,
}

/// The record of one radar scan.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ScanReport {
    pub t: Time,
    pub points_in: usize,
    pub preprocess: PointFilterCounts,
    pub unwrap: UnwrapCounts,
    /// RANSAC inliers (0 when RANSAC failed).
    pub ransac_inliers: usize,
    /// The static points the Doppler stage used: RANSAC's consensus re-selected at the
    /// scan's own noise level (doppler::static_points); 0 when RANSAC failed.
    pub static_points: usize,
    /// The spread of the static points' standardised Doppler residuals (1 when the
    /// working noise level is right; 0 when not measured).
    pub doppler_scale: f64,
    /// The bias-compensated Doppler update's gate statistic (squared Mahalanobis distance
    /// of the 3-vector innovation, χ²(3) if consistent; 0 when there was none).
    pub doppler_nis: f64,
    /// The radar time offset after this scan, s (`[time_offset]`; the scan's `t` is its
    /// stamp plus the offset it was processed with).
    pub time_offset_s: f64,
    /// The radar noise learnt after this scan (doppler::noise_level): the Doppler σ, m/s,
    /// and the true angular σ over the configured one.
    pub learnt_doppler_sigma: f64,
    pub learnt_angle_scale: f64,
    /// Why RANSAC found no ego-velocity, if it did not.
    pub ransac_failure: Option<String>,
    pub doppler: UpdateCounts,
    pub trail: UpdateCounts,
    pub landmark: UpdateCounts,
    /// Trails after the scan.
    pub active_trails: usize,
    /// Landmarks in the state after the scan.
    pub landmarks: usize,
    pub promoted: usize,
    pub retired: usize,
    /// Of `retired`: landmarks retired because two detections fell inside their gate
    /// (`[landmarks] retire_crowded`).
    pub retired_crowded: usize,
    /// Of `retired`: landmarks retired because their latest association costs were too high
    /// for their own scatterer (`[landmarks] consistency_window`).
    pub retired_inconsistent: usize,
    pub clones: usize,
    pub budget: BudgetSkips,
    /// Wall time spent on the scan, seconds.
    pub processing_s: f64,
    /// The same, per stage.
    pub stages: StageTimes,
    /// Things the estimator had to skip or repair, in words.
    pub warnings: Vec<String>,
}
