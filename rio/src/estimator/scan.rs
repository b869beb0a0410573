//! One radar scan through the stages: preprocess, clone, run each stage (within the
//! processing budget), let each finish, check the filter's health.

use super::scan_data::ScanData;
use super::stage::StageReport;
use super::{EstimatorWarning, RioEstimator, ScanReport};
use crate::preprocess::filter_points;
use eskf::Result;
use sensors::RadarScan;
use std::time::Instant;

/// Weight of the newest scan in a stage's smoothed cost (the budget's look-ahead).
const COST_SMOOTHING: f64 = 0.2;

impl RioEstimator {
    /// Runs one scan at the state's current time (the caller propagated to it).
    pub(super) fn process_scan(&mut self, scan: &RadarScan) -> Result<ScanReport> {
        let started = Instant::now();
        self.scan_index += 1;
        let mut report = ScanReport { t: scan.t, points_in: scan.points.len(), ..ScanReport::default() };
        let filtered = filter_points(&scan.points, &self.config.preprocess);
        report.preprocess = filtered.counts;
        if filtered.counts.non_finite > 0 {
            report.warnings.push(EstimatorWarning::NonFinitePointsDropped { count: filtered.counts.non_finite });
        }
        let clone_seq = self.clone_scan_pose(scan)?;
        let mut data = ScanData {
            t: scan.t,
            points: filtered.points,
            outside_angles: filtered.outside_angles,
            clone_seq,
            ..ScanData::default()
        };
        data.set_static_points(None);
        report.preprocess_s = started.elapsed().as_secs_f64();

        // The calibration axes the motion does not excite are held for every update of the
        // scan, and released whatever the stages did.
        report.calibration_axes_held = self.hold_unexcited_calibration()?;
        let ran = self.run_stages(&mut data, started);
        let lap = Instant::now();
        let finished = ran.and_then(|mut stages| self.finish_stages(&mut data, &mut stages).map(|()| stages));
        self.filter.release_held_directions();
        report.stages = finished?;
        report.clones = self.clones.len();
        report.time_offset_s = self.radar_time_offset();
        report.time_offset_sigma_s = self.radar_time_offset_sigma()?;
        for stage in &mut report.stages {
            report.warnings.append(&mut stage.warnings);
        }
        self.check_health(&mut report)?;
        self.recent_imu.clear();
        report.bookkeeping_s = lap.elapsed().as_secs_f64();
        report.processing_s = started.elapsed().as_secs_f64();
        Ok(report)
    }

    /// Holds the axes of the extrinsic rotation the body's motion does not excite
    /// (estimator::excitation), when the rotation is estimated; returns how many.
    fn hold_unexcited_calibration(&mut self) -> Result<usize> {
        let rotation = self.blocks.extrinsics.rotation;
        if self.filter.state().range(rotation)?.is_none() {
            return Ok(0);
        }
        let velocity = self.blocks.imu.velocity;
        let covariance = self.filter.covariance_of(&[velocity.into()])?;
        let covariance = nalgebra::Matrix3::from_fn(|i, j| covariance[(i, j)]);
        let state = self.filter.state();
        let (v, orientation, r_ir) =
            (state.get(velocity)?, state.get(self.blocks.imu.orientation)?, state.get(rotation)?);
        match super::excitation::unexcited_rotation_axes(v, &covariance, orientation, r_ir) {
            Some(axes) => self.filter.hold_directions(rotation, &axes).map(|()| axes.ncols()),
            None => Ok(0),
        }
    }

    /// Clones the pose of the scan's measurement time; returns the clone's sequence number.
    /// With the radar time offset `δt` estimated, that time is `t + δt` and the clone moves
    /// with `δt` at the IMU's velocity and mean angular rate (eskf::Filter::clone_blocks_at_offset):
    /// every stage that measures from the scan's pose then carries the `δt` Jacobian through
    /// the covariance (docs/rio-models.md, "Radar time offset").
    fn clone_scan_pose(&mut self, scan: &RadarScan) -> Result<u64> {
        let Some(offset) = self.blocks.time_offset else { return Ok(self.clones.push(&mut self.filter, scan.t)?.seq) };
        let imu = self.blocks.imu.read(self.filter.state())?;
        let rates = [
            nalgebra::DVector::from_column_slice(imu.v.as_slice()),
            nalgebra::DVector::from_column_slice((self.smoothed_imu.gyro - imu.b_g).as_slice()),
        ];
        Ok(self.clones.push_at_offset(&mut self.filter, scan.t, offset, &rates)?.seq)
    }

    /// Each stage's `process`, in order. The processing budget (docs/flight-stack.md): a
    /// skippable stage whose smoothed cost would take the scan past the budget is skipped,
    /// and so is every skippable stage after it (frozen, not lost).
    fn run_stages(&mut self, data: &mut ScanData, started: Instant) -> Result<Vec<StageReport>> {
        let budget = self.config.online.scan_budget_ms.map(|ms| ms * 1e-3);
        let mut skipping = false;
        let mut reports = Vec::with_capacity(self.scan_stages.len());
        let parts = self.stage_parts();
        let mut ctx = parts.ctx;
        for (stage, cost) in parts.scan_stages.iter_mut().zip(parts.stage_costs.iter_mut()) {
            let mut report = StageReport::new(stage.name());
            if stage.skippable() {
                skipping = skipping || budget.is_some_and(|b| started.elapsed().as_secs_f64() + *cost > b);
                report.skipped = skipping;
            }
            if !report.skipped {
                let lap = Instant::now();
                stage.process(&mut ctx, data, &mut report)?;
                report.seconds = lap.elapsed().as_secs_f64();
                *cost += COST_SMOOTHING * (report.seconds - *cost);
            }
            reports.push(report);
        }
        Ok(reports)
    }

    /// Each stage's `finish`, in order (skipped ones too: they know from their report).
    fn finish_stages(&mut self, data: &mut ScanData, reports: &mut [StageReport]) -> Result<()> {
        let parts = self.stage_parts();
        let mut ctx = parts.ctx;
        for (stage, report) in parts.scan_stages.iter_mut().zip(reports.iter_mut()) {
            let lap = Instant::now();
            stage.finish(&mut ctx, data, report)?;
            report.seconds += lap.elapsed().as_secs_f64();
        }
        Ok(())
    }

    /// Checks the state and covariance after a scan; a broken covariance is an error.
    fn check_health(&mut self, report: &mut ScanReport) -> Result<()> {
        if !self.filter.state().is_valid() {
            return Err(eskf::FilterError::NonFinite("state after a radar scan".into()));
        }
        let diag = self.filter.covariance().diagonal();
        if let Some(i) = diag.iter().position(|v| !v.is_finite() || *v < 0.0) {
            report.warnings.push(EstimatorWarning::CovarianceDiagonal { index: i, value: diag[i] });
            return Err(eskf::FilterError::CovarianceBroken(format!("diagonal entry {i} is {}", diag[i])));
        }
        Ok(())
    }
}
