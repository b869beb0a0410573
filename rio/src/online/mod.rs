//! The streaming interface for flight software (docs/flight-stack.md).
//!
//! A delayed fusion horizon, as PX4's EKF2 does: the filter ([`RioEstimator`]) runs
//! `max_scan_delay_s` behind the newest IMU sample, so a scan that arrives up to that late
//! is still fused at its own time, and the output at IMU rate is the filter state predicted
//! forward through the buffered IMU samples:
//!
//! ```text
//!  IMU ──► buffer (newest max_scan_delay_s) ──► filter (fuses scans at their own time)
//!              │                                   │
//!              └──────── strapdown from the filter state through the buffer ──► latest()
//! ```
//!
//! Fusing late scans this way gives exactly the estimate of in-order delivery with the same
//! delay; the price is that a scan's correction reaches the output `max_scan_delay_s` after
//! the scan. The horizon is at least the later half of the windows the filter averages
//! the IMU over around each scan (`[scan_imu]`: 25 ms, 0.25 s with the radar time offset
//! estimated). The batch `rio run` path uses this interface with delay 0, where the output
//! is the filter state itself, the recording supplying the samples ahead.

mod estimate;
mod output;

pub use estimate::Estimate;
pub use output::Output;

use crate::config::RioConfig;
use crate::estimator::{EstimatorWarning, RioEstimator, ScanReport, SensorHandle, SensorStage};
use eskf::{FilterError, Result, Time};
use sensors::imu::{propagate, ImuInit, ImuMatrix, ImuState};
use sensors::{Extrinsics, ImuSample, RadarScan};
use std::collections::VecDeque;

/// The radar-inertial estimator for live use: push measurements as they arrive, read the
/// latest state at IMU rate.
#[derive(Clone)]
pub struct OnlineEstimator {
    core: RioEstimator,
    /// IMU samples newer than the filter's time, oldest first (the fusion horizon).
    buffer: VecDeque<ImuSample>,
    /// How far the filter runs behind the newest IMU sample.
    delay_ns: i64,
    /// The state at the newest IMU time (the filter's own when the buffer is empty).
    latest: ImuState,
    /// The newest IMU sample pushed.
    newest: ImuSample,
    /// Scans that arrived older than the filter's time (beyond the horizon).
    too_late: usize,
}

impl OnlineEstimator {
    /// A filter starting at `init` (its time and the IMU sample at that time), with the
    /// radar extrinsics `extrinsics` (the initial guess when calibration is estimated).
    /// `config.online` sets the delay and the processing budget.
    ///
    /// The filter runs at least [`ScanImuConfig::lookahead_s`](crate::config::ScanImuConfig::lookahead_s)
    /// behind, so that each scan's IMU readings are averaged over windows centred on it.
    pub fn new(config: RioConfig, init: &ImuInit, first_sample: ImuSample, extrinsics: &Extrinsics) -> Result<Self> {
        let lookahead_s = config.scan_imu.lookahead_s(config.time_offset.estimate);
        let horizon_s = config.online.max_scan_delay_s.max(lookahead_s);
        Self::with_horizon(config, init, first_sample, extrinsics, horizon_s)
    }

    /// The same over a recording, whose samples after each one come with it
    /// ([`push_imu_seeing`](Self::push_imu_seeing)): the filter runs only
    /// `max_scan_delay_s` behind (with the default 0, its output is the filter's own state).
    pub fn over_recording(
        config: RioConfig,
        init: &ImuInit,
        first_sample: ImuSample,
        extrinsics: &Extrinsics,
    ) -> Result<Self> {
        let horizon_s = config.online.max_scan_delay_s;
        Self::with_horizon(config, init, first_sample, extrinsics, horizon_s)
    }

    fn with_horizon(
        config: RioConfig,
        init: &ImuInit,
        first_sample: ImuSample,
        extrinsics: &Extrinsics,
        horizon_s: f64,
    ) -> Result<Self> {
        let delay_s = config.online.max_scan_delay_s;
        if !(delay_s.is_finite() && (0.0..=10.0).contains(&delay_s)) {
            return Err(FilterError::model("online", format!("max_scan_delay_s = {delay_s}: must be in [0, 10] s")));
        }
        if let Some(b) = config.online.scan_budget_ms {
            if !(b.is_finite() && b >= 0.0) {
                return Err(FilterError::model("online", format!("scan_budget_ms = {b}: must be finite and >= 0")));
            }
        }
        let core = RioEstimator::new(config, init, first_sample, extrinsics)?;
        Ok(OnlineEstimator {
            latest: core.imu_state(),
            newest: ImuSample { t: core.time(), ..first_sample },
            core,
            buffer: VecDeque::new(),
            delay_ns: (horizon_s * 1e9).round() as i64,
            too_late: 0,
        })
    }

    /// Takes one IMU sample. The filter advances to `sample.t` minus the horizon,
    /// fusing the scans queued up to there; returns their reports. A sample not after the
    /// newest one, or with a non-finite reading, is skipped with a warning.
    pub fn push_imu(&mut self, sample: ImuSample) -> Result<Vec<ScanReport>> {
        self.push_imu_seeing(sample, &[])
    }

    /// [`push_imu`](Self::push_imu), with `ahead` the samples after `sample` where the
    /// caller has them (a recording): the filter's window around each scan reaches into
    /// them where the buffer holds nothing newer (RioEstimator::push_imu_seeing).
    pub fn push_imu_seeing(&mut self, sample: ImuSample, ahead: &[ImuSample]) -> Result<Vec<ScanReport>> {
        if sample.t <= self.newest.t || !sample.is_finite() {
            // The filter skips it with its warning.
            return self.core.push_imu(sample);
        }
        self.buffer.push_back(sample);
        self.newest = sample;
        let horizon = Time(sample.t.0 - self.delay_ns);
        let mut reports = Vec::new();
        let samples_before = self.core.sample_reports_waiting();
        while let Some(s) = self.buffer.front() {
            if s.t > horizon {
                break;
            }
            let s = self.buffer.pop_front().expect("front exists");
            let buffered = &*self.buffer.make_contiguous();
            reports.extend(self.core.push_imu_seeing(s, if buffered.is_empty() { ahead } else { buffered })?);
        }
        let fused = !reports.is_empty() || self.core.sample_reports_waiting() != samples_before;
        self.latest = if fused || self.buffer.len() <= 1 {
            // A correction (or no lag): predict again from the filter's state.
            self.predict_from_filter(None)
        } else {
            // No new correction: one more strapdown step from the previous output.
            let prev = self.buffer[self.buffer.len() - 2];
            sensors::imu::integrate(&self.latest, &prev, &sample)
        };
        Ok(reports)
    }

    /// Takes one radar scan. It is fused at its own time once the filter gets there; a
    /// scan older than the filter's time (later than `max_scan_delay_s`) is fused at the
    /// filter's time, with a warning in its report, and counted in [`too_late`](Self::too_late).
    pub fn push_scan(&mut self, scan: RadarScan) {
        if self.core.measurement_time(&scan) < self.core.time() {
            self.too_late += 1;
        }
        self.core.push_scan(scan);
    }

    /// Takes one sample of a sensor stage (`filter_mut().add_sensor_stage`): fused at its
    /// own time once the filter gets there, like a scan.
    pub fn push_sample<S: SensorStage>(&mut self, handle: &SensorHandle<S>, t: Time, sample: S::Sample) {
        self.core.push_sample(handle, t, sample);
    }

    /// Fuses everything buffered (at the end of a recording): the filter catches up with
    /// the newest IMU sample.
    pub fn flush(&mut self) -> Result<Vec<ScanReport>> {
        let mut reports = Vec::new();
        while let Some(s) = self.buffer.pop_front() {
            reports.extend(self.core.push_imu_seeing(s, self.buffer.make_contiguous())?);
        }
        self.latest = self.core.imu_state();
        Ok(reports)
    }

    /// The state at the newest IMU sample, with the bias-corrected rates.
    pub fn latest(&self) -> Output {
        Output::new(self.newest.t, self.latest, &self.newest)
    }

    /// [`latest`](Self::latest) with its pose covariance and the extrinsics.
    pub fn estimate(&mut self) -> Estimate {
        let latest = self.latest();
        let cov = self.latest_covariance();
        let block = |k: usize| nalgebra::Matrix3::from_fn(|i, j| cov[(k + i, k + j)]);
        Estimate {
            t: latest.t,
            state: latest.state,
            covariance: sensors::PoseCovariance { position: block(0), orientation: block(3) },
            imu_variance: std::array::from_fn(|k| cov[(k, k)]),
            extrinsics: self.filter().extrinsics(),
        }
    }

    /// The 15 × 15 covariance of [`latest`](Self::latest) ([δp, δθ, δv, δb_a, δb_g]): the
    /// filter's, propagated through the buffered samples.
    pub fn latest_covariance(&mut self) -> ImuMatrix {
        let mut p = self.filter_covariance();
        let mut state = self.core.imu_state();
        let mut prev = self.core.last_imu();
        let noise = self.core.config().imu;
        for s in &self.buffer {
            let step = propagate(&state, &prev, s, &noise);
            p = step.phi * p * step.phi.transpose() + step.q;
            state = step.state;
            prev = *s;
        }
        0.5 * (p + p.transpose())
    }

    /// The state predicted to `t`: from the filter through the buffered samples, then with
    /// the newest IMU reading held. `t` must not be before the filter's time.
    pub fn predict(&self, t: Time) -> Result<Output> {
        if t < self.core.time() {
            return Err(FilterError::model(
                "online",
                format!("cannot predict to {t}: before the filter's time {}", self.core.time()),
            ));
        }
        if t == self.newest.t {
            return Ok(self.latest());
        }
        let state = self.predict_from_filter(Some(t));
        let held = self.buffer.iter().rev().find(|s| s.t <= t).copied().unwrap_or(self.core.last_imu());
        Ok(Output::new(t, state, &held))
    }

    /// The filter behind the horizon: extrinsics, landmarks, covariance, configuration.
    pub fn filter(&self) -> &RioEstimator {
        &self.core
    }

    /// The same, mutable (e.g. for `RioEstimator::imu_covariance`).
    pub fn filter_mut(&mut self) -> &mut RioEstimator {
        &mut self.core
    }

    /// Scans that arrived later than `max_scan_delay_s` so far.
    pub fn too_late(&self) -> usize {
        self.too_late
    }

    /// Warnings about the input streams, drained.
    pub fn take_warnings(&mut self) -> Vec<EstimatorWarning> {
        self.core.take_warnings()
    }

    /// Strapdown from the filter's state through the buffer, to `until` (default: the
    /// newest sample), holding the last reading beyond it.
    fn predict_from_filter(&self, until: Option<Time>) -> ImuState {
        let until = until.unwrap_or(self.newest.t);
        let mut state = self.core.imu_state();
        let mut prev = self.core.last_imu();
        for s in &self.buffer {
            if s.t > until {
                break;
            }
            state = sensors::imu::integrate(&state, &prev, s);
            prev = *s;
        }
        if until > prev.t {
            state = sensors::imu::integrate(&state, &prev, &ImuSample { t: until, ..prev });
        }
        state
    }

    fn filter_covariance(&mut self) -> ImuMatrix {
        let p = self.core.imu_covariance();
        ImuMatrix::from_fn(|i, j| p[(i, j)])
    }
}
