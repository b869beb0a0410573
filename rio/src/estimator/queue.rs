//! The measurements waiting for the IMU to reach their time, and the loop that
//! propagates to each and hands it to its stages.

use super::stage::{SampleReport, SensorHandle, SensorStage, StageReport};
use super::{interpolate, EstimatorWarning, RioEstimator, ScanReport, IMU_GAP_WARNING_S};
use eskf::{Result, Time};
use sensors::imu::ImuInterval;
use sensors::{ImuSample, RadarScan};
use std::any::Any;
use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Most IMU samples kept between two scans (10 s at 400 Hz).
const MAX_RECENT_IMU: usize = 4096;

/// A sensor-stage sample in the queue.
#[derive(Clone)]
struct QueuedSample {
    t: Time,
    stage: usize,
    sample: Arc<dyn Any + Send + Sync>,
}

/// Scans (by stamp) and sensor samples (by time), each in time order.
#[derive(Clone, Default)]
pub(super) struct Pending {
    scans: VecDeque<RadarScan>,
    samples: VecDeque<QueuedSample>,
}

/// The next measurement due.
enum Due {
    Scan(RadarScan),
    Sample(QueuedSample),
}

impl RioEstimator {
    /// Queues a scan; it is processed once the IMU has reached its time. A scan older
    /// than the state (it arrived after newer IMU samples) is processed at the
    /// state's time, with a warning in its report.
    pub fn push_scan(&mut self, scan: RadarScan) {
        let scans = &mut self.pending.scans;
        let at = scans.iter().position(|s| s.t > scan.t).unwrap_or(scans.len());
        scans.insert(at, scan);
    }

    /// Queues a sample of a sensor stage, taken at `t` on the IMU clock; processed as a
    /// scan is (a late one at the state's time, with a warning).
    pub fn push_sample<S: SensorStage>(&mut self, handle: &SensorHandle<S>, t: Time, sample: S::Sample) {
        let samples = &mut self.pending.samples;
        let at = samples.iter().position(|s| s.t > t).unwrap_or(samples.len());
        samples.insert(at, QueuedSample { t, stage: handle.index, sample: Arc::new(sample) });
    }

    /// Propagates to `sample` and processes every queued measurement up to its time.
    /// Returns the reports of the scans processed (the sensor stages' go to
    /// [`take_sample_reports`](Self::take_sample_reports)). A sample not after the state's
    /// time, or with a non-finite reading, is skipped with a warning.
    pub fn push_imu(&mut self, sample: ImuSample) -> Result<Vec<ScanReport>> {
        self.push_imu_seeing(sample, &[])
    }

    /// [`push_imu`](Self::push_imu), with `ahead` the IMU samples already received after
    /// `sample` (in time order): a scan's angular rate and acceleration are averaged over
    /// windows centred on it (`[scan_imu]`), as far as the samples seen and these reach.
    /// A caller holding [`ScanImuConfig::lookahead_s`](crate::config::ScanImuConfig::lookahead_s)
    /// of samples ahead gives every scan its whole windows (rio::online does).
    pub fn push_imu_seeing(&mut self, sample: ImuSample, ahead: &[ImuSample]) -> Result<Vec<ScanReport>> {
        if sample.t <= self.last_imu.t {
            self.warnings.push(EstimatorWarning::ImuNotAfter { t: sample.t, last: self.last_imu.t });
            return Ok(Vec::new());
        }
        if !sample.is_finite() {
            // A driver fault: skip it; the next good sample propagates over the hole.
            self.warnings.push(EstimatorWarning::ImuNonFinite { t: sample.t });
            return Ok(Vec::new());
        }
        self.imu_window.record(sample);
        let mut reports = Vec::new();
        // The sample's propagation, in pieces where measurements fall inside its interval.
        let mut propagation = Duration::ZERO;
        while let Some((at, due)) = self.next_due(sample.t) {
            let late = at < self.last_imu.t;
            if at > self.last_imu.t {
                let at_measurement = interpolate(&self.last_imu, &sample, at);
                let started = Instant::now();
                self.propagate_to(at_measurement)?;
                propagation += started.elapsed();
            }
            let now = self.last_imu.t;
            match due {
                // From here on the scan's time is its measurement time on the IMU's clock.
                Due::Scan(scan) => {
                    self.smoothed_imu = self.imu_window.centred_mean(&self.last_imu, ahead);
                    let mut report = self.process_scan(&RadarScan { t: at, ..scan })?;
                    self.timing.radar_scan.record(Duration::from_secs_f64(report.processing_s));
                    report.warnings.extend(late.then_some(EstimatorWarning::LateScan { at, now }));
                    reports.push(report);
                }
                Due::Sample(queued) => {
                    self.process_sample(&queued, late.then_some(EstimatorWarning::LateSample { at, now }))?
                }
            }
        }
        let started = Instant::now();
        self.propagate_to(sample)?;
        self.timing.imu_propagation.record(propagation + started.elapsed());
        Ok(reports)
    }

    /// The earliest queued measurement due by `until`, with its time on the IMU clock.
    fn next_due(&mut self, until: Time) -> Option<(Time, Due)> {
        let scan_at = self.pending.scans.front().map(|s| self.measurement_time(s)).filter(|t| *t <= until);
        let sample_at = self.pending.samples.front().map(|s| s.t).filter(|t| *t <= until);
        match (scan_at, sample_at) {
            (Some(a), b) if b.is_none_or(|b| a <= b) => Some((a, Due::Scan(self.pending.scans.pop_front()?))),
            (_, Some(b)) => Some((b, Due::Sample(self.pending.samples.pop_front()?))),
            _ => None,
        }
    }

    fn process_sample(&mut self, queued: &QueuedSample, warning: Option<EstimatorWarning>) -> Result<()> {
        let parts = self.stage_parts();
        let (stage, mut ctx) = (&mut parts.sensor_stages[queued.stage], parts.ctx);
        let mut report = StageReport::new(stage.name());
        report.warnings.extend(warning);
        let started = Instant::now();
        stage.process_any(&mut ctx, queued.sample.as_ref(), &mut report)?;
        report.seconds = started.elapsed().as_secs_f64();
        self.sample_reports.push(SampleReport { t: self.last_imu.t, stage: report });
        Ok(())
    }

    pub(super) fn propagate_to(&mut self, sample: ImuSample) -> Result<()> {
        let dt = sample.t.seconds_since(self.last_imu.t);
        if dt <= 0.0 {
            return Ok(());
        }
        if dt > IMU_GAP_WARNING_S {
            self.warnings.push(EstimatorWarning::ImuGap { dt, before: sample.t });
        }
        self.filter.propagate(&self.process, &ImuInterval { from: self.last_imu, to: sample })?;
        self.last_imu = sample;
        if self.recent_imu.len() >= MAX_RECENT_IMU {
            // No scan for a long while: keep the newest half.
            self.recent_imu.drain(..MAX_RECENT_IMU / 2);
        }
        self.recent_imu.push(sample);
        Ok(())
    }
}
