//! The radar-inertial odometry estimator (paper section III).
//!
//! IMU samples propagate the state; each radar scan is processed at its own time
//! (the estimator waits for the first IMU sample after the scan and interpolates):
//!
//! ```text
//! scan --> preprocess --> clone the current pose into the FIFO
//!      --> Doppler: unwrap aliasing, RANSAC inliers, per-point update (eq. 7)
//!      --> associate detections with landmarks, then with trails (predicted into
//!          the current radar frame, Mahalanobis gate, Hungarian assignment)
//!      --> landmark-distance updates (eqs. 4, 6), trail-distance updates (eqs. 3, 5)
//!      --> promote long trails to landmarks; retire unseen landmarks
//!      --> report
//! ```
//! docs/rio.md describes every step and its configuration.

mod doppler;
mod report;
mod scan;

pub use report::{BudgetSkips, ScanReport, StageTimes, UpdateCounts};

use crate::config::RioConfig;
use crate::doppler::noise_level::DopplerNoiseLevel;
use crate::models::{Calibration, RadarExtrinsics};
use crate::trails::Trails;
use eskf::{BlockId, CloneFifo, Filter, LandmarkPool, Result, Time};
use nalgebra::{DMatrix, Vector3};
use sensors::imu::{ImuBlocks, ImuInit, ImuInterval, ImuProcessModel, ImuState};
use sensors::{Extrinsics, ImuSample, RadarScan};
use std::collections::VecDeque;

/// Bookkeeping of one persistent landmark.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LandmarkTrack {
    /// Index of the scan it was last matched in.
    pub last_seen: u64,
    pub hits: usize,
    /// The association costs (squared Mahalanobis distances) of its latest matches, oldest
    /// first, at most `[landmarks] consistency_window` of them.
    pub recent_costs: VecDeque<f64>,
}

impl LandmarkTrack {
    /// Records the cost of a match; true if the latest `window` costs sum beyond `limit`
    /// (the landmark is being matched with something that is not its scatterer).
    fn matched(&mut self, scan: u64, cost: f64, window: usize, limit: f64) -> bool {
        self.last_seen = scan;
        self.hits += 1;
        if window == 0 {
            return false;
        }
        self.recent_costs.push_back(cost);
        while self.recent_costs.len() > window {
            self.recent_costs.pop_front();
        }
        self.recent_costs.len() == window && self.recent_costs.iter().sum::<f64>() > limit
    }
}

/// IMU intervals longer than this are reported (the propagation still runs).
const IMU_GAP_WARNING_S: f64 = 0.05;

/// The estimator: a filter with IMU, calibration, clone and landmark blocks, plus trails.
#[derive(Clone)]
pub struct RioEstimator {
    config: RioConfig,
    filter: Filter,
    imu: ImuBlocks,
    process: ImuProcessModel,
    extrinsics: RadarExtrinsics,
    clones: CloneFifo,
    landmarks: LandmarkPool<LandmarkTrack>,
    trails: Trails,
    /// The latest IMU sample the state has been propagated to.
    last_imu: ImuSample,
    pending: VecDeque<RadarScan>,
    scan_index: u64,
    warnings: Vec<String>,
    /// Smoothed wall time of the trail stage, s (the budget's look-ahead).
    trail_stage_s: f64,
    /// Scans in a row whose Doppler update failed its gate (`gating.doppler_reset_after`).
    doppler_rejected_in_a_row: usize,
    /// The radar's noise as its Doppler residuals show it (doppler::noise_level).
    noise_level: DopplerNoiseLevel,
    /// The radar time offset `δt`, when estimated (`[time_offset]`).
    time_offset: Option<BlockId<f64>>,
}

impl RioEstimator {
    /// A filter starting at `init` (its time and the IMU sample at that time) with the
    /// radar extrinsics `extrinsics` (the initial guess when calibration is estimated).
    pub fn new(config: RioConfig, init: &ImuInit, first_sample: ImuSample, extrinsics: &Extrinsics) -> Result<Self> {
        let mut filter = Filter::new();
        let imu = ImuBlocks::add_to(&mut filter, init)?;
        let calibration = if config.calibration.estimate {
            Calibration::Estimated {
                translation_sigma: config.calibration.translation_sigma,
                rotation_sigma: config.calibration.rotation_sigma_deg.to_radians(),
            }
        } else {
            Calibration::Fixed
        };
        let extrinsics = RadarExtrinsics::add_to(&mut filter, extrinsics, calibration)?;
        let clones = CloneFifo::new("clone", &[imu.position.any(), imu.orientation.any()], config.clones.count.max(1));
        let landmarks = LandmarkPool::new("landmark", config.landmarks.capacity);
        let process = ImuProcessModel::new(imu, config.imu);
        if config.consistency.observability_constrained {
            constrain_gauge(&mut filter, &imu, &init.state)?;
        }
        let offset = &config.time_offset;
        let time_offset = if offset.estimate {
            Some(filter.add_block("radar time offset", offset.initial_s, &[offset.prior_sigma_s])?)
        } else {
            None
        };
        let noise_level = DopplerNoiseLevel::new(config.radar.doppler_sigma, config.radar.typical_direction_term());
        Ok(RioEstimator {
            config,
            filter,
            imu,
            process,
            extrinsics,
            clones,
            landmarks,
            trails: Trails::default(),
            last_imu: ImuSample { t: init.t, ..first_sample },
            pending: VecDeque::new(),
            scan_index: 0,
            warnings: Vec::new(),
            trail_stage_s: 0.0,
            doppler_rejected_in_a_row: 0,
            noise_level,
            time_offset,
        })
    }

    pub fn config(&self) -> &RioConfig {
        &self.config
    }

    /// The time the state refers to.
    pub fn time(&self) -> Time {
        self.last_imu.t
    }

    /// The IMU sample the state was last propagated with (its time is the state's).
    pub fn last_imu(&self) -> ImuSample {
        self.last_imu
    }

    /// The nominal IMU state.
    pub fn imu_state(&self) -> ImuState {
        self.imu.read(self.filter.state()).expect("the IMU blocks live as long as the estimator")
    }

    /// The current extrinsics estimate (or the fixed value).
    pub fn extrinsics(&self) -> Extrinsics {
        self.extrinsics.read(self.filter.state()).expect("the calibration blocks live as long as the estimator")
    }

    /// The 15 x 15 covariance of the IMU error state [δp, δθ, δv, δb_a, δb_g].
    pub fn imu_covariance(&mut self) -> DMatrix<f64> {
        self.filter.covariance_of(&self.imu.all()).expect("the IMU blocks are estimated")
    }

    /// Standard deviations of the extrinsics (translation m, rotation rad), if estimated.
    pub fn extrinsics_sigmas(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let t = self.filter.sigmas(self.extrinsics.translation).ok()?;
        let r = self.filter.sigmas(self.extrinsics.rotation).ok()?;
        Some((Vector3::from_column_slice(&t), Vector3::from_column_slice(&r)))
    }

    /// The filter, for inspection (layout, covariance).
    pub fn filter(&mut self) -> &mut Filter {
        &mut self.filter
    }

    /// The radar noise learnt so far: Doppler σ (m/s) and the ratio of the true angular σ
    /// to the configured one (docs/rio-models.md, "Radar noise from the data").
    pub fn learnt_radar_noise(&self) -> (f64, f64) {
        (self.noise_level.doppler_variance().sqrt(), self.noise_level.direction_scale().sqrt())
    }

    /// The radar time offset `δt`, s: a scan stamped `t` was measured at `t + δt`.
    pub fn radar_time_offset(&self) -> f64 {
        match self.time_offset {
            Some(id) => *self.filter.state().get(id).expect("the time-offset block lives as long as the estimator"),
            None => self.config.time_offset.initial_s,
        }
    }

    /// The IMU time at which `scan` was measured (its stamp plus the time offset).
    pub fn measurement_time(&self, scan: &RadarScan) -> Time {
        scan.t.plus_seconds(self.radar_time_offset())
    }

    pub fn landmark_count(&self) -> usize {
        self.landmarks.len()
    }

    /// Warnings about the IMU stream (gaps, out-of-order or non-finite samples), drained.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// Queues a scan; it is processed once the IMU has reached its time. A scan older
    /// than the state (it arrived after newer IMU samples) is processed at the
    /// state's time, with a warning in its report.
    pub fn push_scan(&mut self, scan: RadarScan) {
        let at = self.pending.iter().position(|s| s.t > scan.t).unwrap_or(self.pending.len());
        self.pending.insert(at, scan);
    }

    /// Propagates to `sample` and processes every queued scan up to its time.
    /// Returns the reports of the scans processed. A sample not after the state's
    /// time, or with a non-finite reading, is skipped with a warning.
    pub fn push_imu(&mut self, sample: ImuSample) -> Result<Vec<ScanReport>> {
        if sample.t <= self.last_imu.t {
            self.warnings.push(format!("IMU sample at {} is not after {}: skipped", sample.t, self.last_imu.t));
            return Ok(Vec::new());
        }
        if !(sample.accel.iter().chain(sample.gyro.iter()).all(|c| c.is_finite())) {
            // A driver fault: skip it; the next good sample propagates over the hole.
            self.warnings.push(format!("IMU sample at {} is non-finite: skipped", sample.t));
            return Ok(Vec::new());
        }
        let mut reports = Vec::new();
        while let Some(scan) = self.pending.front() {
            let at = self.measurement_time(scan);
            if at > sample.t {
                break;
            }
            // From here on the scan's time is its measurement time on the IMU's clock.
            let scan = RadarScan { t: at, ..self.pending.pop_front().expect("front exists") };
            let late = scan.t < self.last_imu.t;
            if !late && scan.t > self.last_imu.t {
                let at_scan = interpolate(&self.last_imu, &sample, scan.t);
                self.propagate_to(at_scan)?;
            }
            let mut report = self.process_scan(&scan)?;
            if late {
                report.warnings.push(format!("late scan at {} processed at {}", scan.t, self.last_imu.t));
            }
            reports.push(report);
        }
        self.propagate_to(sample)?;
        Ok(reports)
    }

    fn propagate_to(&mut self, sample: ImuSample) -> Result<()> {
        let dt = sample.t.seconds_since(self.last_imu.t);
        if dt <= 0.0 {
            return Ok(());
        }
        if dt > IMU_GAP_WARNING_S {
            self.warnings.push(format!("IMU gap of {dt:.3} s before {}", sample.t));
        }
        self.filter.propagate(&self.process, &ImuInterval { from: self.last_imu, to: sample })?;
        self.last_imu = sample;
        Ok(())
    }
}

/// The unobservable directions of radar-inertial odometry (docs/framework.md,
/// "Observability-constrained update"): a global translation moves the position,
/// `δp = I`, and a global rotation `δψ` about world z moves the position by `e_z × p`,
/// the velocity by `e_z × v` and the body-frame orientation error by `R_WIᵀ e_z`
/// (right perturbation). Biases and extrinsics do not move; clones and landmarks get
/// their rows from the filter as they are added.
fn constrain_gauge(filter: &mut Filter, imu: &ImuBlocks, state: &ImuState) -> Result<()> {
    let ez = Vector3::z();
    let mut position = DMatrix::<f64>::zeros(3, 4);
    position.view_mut((0, 0), (3, 3)).fill_with_identity();
    position.view_mut((0, 3), (3, 1)).copy_from(&ez.cross(&state.p));
    let mut orientation = DMatrix::<f64>::zeros(3, 4);
    orientation.view_mut((0, 3), (3, 1)).copy_from(&state.q.inverse_transform_vector(&ez));
    let mut velocity = DMatrix::<f64>::zeros(3, 4);
    velocity.view_mut((0, 3), (3, 1)).copy_from(&ez.cross(&state.v));
    filter.set_unobservable_directions(&[
        (imu.position.any(), position),
        (imu.orientation.any(), orientation),
        (imu.velocity.any(), velocity),
    ])
}

/// The IMU sample at `t` between `a` and `b`, linearly interpolated.
fn interpolate(a: &ImuSample, b: &ImuSample, t: Time) -> ImuSample {
    let span = b.t.seconds_since(a.t);
    let s = if span > 0.0 { (t.seconds_since(a.t) / span).clamp(0.0, 1.0) } else { 1.0 };
    ImuSample { t, accel: a.accel.lerp(&b.accel, s), gyro: a.gyro.lerp(&b.gyro, s) }
}

#[cfg(test)]
mod tests {
    use super::LandmarkTrack;

    #[test]
    fn a_landmark_is_inconsistent_only_when_its_latest_costs_add_up_beyond_the_limit() {
        let limit = eskf::chi2::quantile(0.99, 15);
        let mut own = LandmarkTrack::default();
        // Costs of a landmark matched with its own scatterer average 3 (χ²(3)).
        for k in 0..20u64 {
            assert!(!own.matched(k, [1.0, 5.0, 3.0, 2.0, 4.0][k as usize % 5], 5, limit));
        }
        assert_eq!((own.hits, own.last_seen, own.recent_costs.len()), (20, 19, 5));
        // Matched with a neighbour: each cost alone passes the 3-DOF gate (11.3), five in a row do not.
        let mut neighbour = LandmarkTrack::default();
        let verdicts: Vec<bool> = (0..5).map(|k| neighbour.matched(k, 8.0, 5, limit)).collect();
        assert_eq!(verdicts, [false, false, false, false, true]);
        // Window 0: the test is off.
        let mut off = LandmarkTrack::default();
        assert!((0..10).all(|k| !off.matched(k, 100.0, 0, limit)));
        assert!(off.recent_costs.is_empty());
    }
}
