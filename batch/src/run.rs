//! Running the estimator over a time-ordered stream of records, with what the
//! summary, the metrics and the plots need.

use crate::rerun::{run_again, CalibrationPass};
use eskf::Time;
use nalgebra::Vector3;
use rio::estimator::{EstimatorTiming, SampleReport};
use rio::stages::BarometerStage;
pub use rio::Estimate;
use rio::{EstimatorWarning, OnlineEstimator, RioConfig, ScanReport};
use sensors::imu::{
    define_world_frame, init_from_rest, init_from_state, ImuInit, ImuNoise, ImuState, InitSigmas, RestInitConfig,
};
use sensors::{Extrinsics, ImuSample, Record, StampedPose};
use std::time::Instant;

/// How the filter starts.
#[derive(Clone, Copy, Debug)]
pub enum Start {
    /// From a given pose at rest (e.g. the first ground-truth pose), with zero biases.
    Pose(StampedPose),
    /// From the rest period at the start of the recording (sensors::imu::init_from_rest):
    /// roll, pitch and the biases from the IMU. Position and yaw are the world frame's
    /// definition, not estimates: those of `reference` if given (e.g. the first
    /// ground-truth pose, so that the estimate is expressed in the ground truth's frame),
    /// else zero; with no uncertainty either way (sensors::imu::define_world_frame).
    Rest { reference: Option<StampedPose> },
}

/// Seconds of IMU data searched for the initial rest period. The detector ends the
/// rest where it resolves a take-off, but one as gentle as the simulated mission's
/// (acceleration rising from zero) is resolved late: up to 0.8 s after it at the
/// drone noise, 2.4-6.6 s at three times it (docs/imu.md). The bound keeps the start
/// inside any rest of this length, whatever the vibration.
pub const REST_SEARCH_S: f64 = 2.0;

/// Why a run failed. [`RunError::is_bad_input`] tells the recording's fault from the
/// estimator's.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The recording holds no IMU sample.
    #[error("the recording has no IMU samples")]
    NoImu,
    /// The filter cannot start from the recording's beginning (no rest period found).
    #[error("cannot start the filter: {0}")]
    Start(#[from] sensors::imu::InitError),
    /// The estimator failed while running.
    #[error("estimator: {0}")]
    Estimator(#[from] eskf::FilterError),
}

impl RunError {
    /// The recording cannot be run as it is (a user's to fix), rather than the estimator failing.
    pub fn is_bad_input(&self) -> bool {
        matches!(self, RunError::NoImu | RunError::Start(_))
    }
}

fn initial_state(records: &[Record], start: Start, filter_noise: &ImuNoise) -> Result<RestStart, RunError> {
    let imu: Vec<ImuSample> =
        records.iter().filter_map(|r| if let Record::Imu(s) = r { Some(*s) } else { None }).collect();
    let Some(first) = imu.first().copied() else {
        return Err(RunError::NoImu);
    };
    match start {
        Start::Pose(pose) => {
            let state = ImuState {
                p: pose.position,
                q: pose.orientation,
                v: Default::default(),
                b_a: Default::default(),
                b_g: Default::default(),
            };
            Ok(RestStart { init: init_from_state(first.t, state, &InitSigmas::default()), first, rest: Vec::new() })
        }
        Start::Rest { reference } => Ok(start_from_rest(&imu, filter_noise, reference)?),
    }
}

/// A start from rest: the filter's initial state, the IMU sample it starts at (the rest's
/// last) and the rest's samples (for `RioEstimator::started_at_rest`; empty for a start
/// from a given pose).
#[derive(Clone, Debug)]
pub struct RestStart {
    pub init: ImuInit,
    pub first: ImuSample,
    pub rest: Vec<ImuSample>,
}

/// The filter's start from the rest at the beginning of `imu` (the first [`REST_SEARCH_S`]
/// of it searched): roll, pitch and the biases from the rest. The start defines the world
/// frame (sensors::imu::define_world_frame): at the reference's position and yaw when
/// there is one, else at the origin with zero yaw; either way with no gauge uncertainty, so
/// a run with a reference is the run without one moved to the reference's pose.
pub fn start_from_rest(
    imu: &[ImuSample],
    filter_noise: &ImuNoise,
    reference: Option<StampedPose>,
) -> Result<RestStart, sensors::imu::InitError> {
    let first = imu.first().map_or(Time(0), |s| s.t);
    let window: Vec<ImuSample> =
        imu.iter().take_while(|s| s.t.seconds_since(first) <= REST_SEARCH_S).copied().collect();
    // The detector measures the noise in the data; the filter's densities are its floor.
    let (mut init, period) = init_from_rest(&window, filter_noise, &RestInitConfig::default())?;
    let (position, yaw) = reference.map_or((Vector3::zeros(), 0.0), |r| (r.position, r.orientation.euler_angles().2));
    define_world_frame(&mut init, position, yaw);
    Ok(RestStart { init, first: window[period.last], rest: window[period.first..=period.last].to_vec() })
}

/// The poses and pose covariances of the estimator's output, aligned index by index (what
/// rio_eval's `evaluate_with_covariances` takes).
pub fn estimated_poses(estimates: &[Estimate]) -> (Vec<StampedPose>, Vec<sensors::PoseCovariance>) {
    estimates
        .iter()
        .map(|e| (StampedPose { t: e.t, position: e.state.p, orientation: e.state.q }, e.covariance))
        .unzip()
}

/// The median and tail of `timing`, `per_second` units a second (1e6: µs); None when
/// nothing was timed.
pub fn spread_of(timing: &rio::estimator::DurationHistogram, per_second: f64) -> Option<rio_eval::Spread> {
    let q = timing.quantiles()?;
    Some(rio_eval::Spread { median: q.median * per_second, p90: q.p90 * per_second, p99: q.p99 * per_second })
}

/// Everything one run produced.
pub struct RunOutput {
    pub estimates: Vec<Estimate>,
    pub scans: Vec<ScanReport>,
    /// What each sensor-stage sample (the barometer's) did.
    pub samples: Vec<SampleReport>,
    pub final_extrinsics: Extrinsics,
    /// The filter's standard deviations of the final extrinsics per axis: translation (m,
    /// along the IMU's axes) and rotation (rad, about the radar's axes, those of its right
    /// perturbation); None when they were not estimated.
    pub final_extrinsics_sigmas: Option<(Vector3<f64>, Vector3<f64>)>,
    pub imu_steps: usize,
    /// Wall time of the whole run, seconds.
    pub wall_s: f64,
    /// The estimator's own cost per IMU propagation and per scan.
    pub timing: EstimatorTiming,
    /// The estimator's warnings about the input streams (the scans' are in `scans`).
    pub warnings: Vec<EstimatorWarning>,
    /// Each run of the recording, the last one's output being this (more than one where
    /// the calibration it started from was far off: [`crate::rerun`]; a live session has one).
    pub passes: Vec<CalibrationPass>,
}

impl RunOutput {
    /// Nothing produced yet, the extrinsics at `extrinsics`.
    pub fn starting_at(extrinsics: Extrinsics) -> Self {
        RunOutput {
            estimates: Vec::new(),
            scans: Vec::new(),
            samples: Vec::new(),
            final_extrinsics: extrinsics,
            final_extrinsics_sigmas: None,
            imu_steps: 0,
            wall_s: 0.0,
            timing: EstimatorTiming::default(),
            warnings: Vec::new(),
            passes: Vec::new(),
        }
    }
}

/// Runs the estimator over `records` (time-ordered), starting at `start`, with the
/// initial extrinsics `extrinsics`.
pub fn run(
    records: &[Record],
    config: &RioConfig,
    extrinsics: &Extrinsics,
    start: Start,
) -> Result<RunOutput, RunError> {
    run_with_progress(records, config, extrinsics, start, &mut |_| {})
}

/// Records between two calls of the progress callback of [`run_with_progress`].
pub const PROGRESS_EVERY: usize = 1000;

/// [`run`], calling `progress(records_done)` every [`PROGRESS_EVERY`] records and at the end.
pub fn run_with_progress(
    records: &[Record],
    config: &RioConfig,
    extrinsics: &Extrinsics,
    start: Start,
    progress: &mut dyn FnMut(usize),
) -> Result<RunOutput, RunError> {
    run_with_hooks(records, config, extrinsics, start, progress, &mut |_| {})
}

/// [`run_with_progress`], also calling `on_estimate` with each estimate as soon as it is made
/// (the MAVLink bridge streams them while the run goes).
///
/// When the first run moves the calibration beyond its prior, and as long as a run's data
/// rule out the calibration it started from (`calibration.rerun_beyond_probability`), the
/// recording is run again from the learnt calibration, up to `calibration.max_reruns`
/// times ([`crate::rerun`]); the output is the last run's, and [`RunOutput::passes`] says
/// where each started and how far it moved. `on_estimate` sees every run's estimates: a
/// caller that streams them sets `max_reruns` to 0.
pub fn run_with_hooks(
    records: &[Record],
    config: &RioConfig,
    extrinsics: &Extrinsics,
    start: Start,
    progress: &mut dyn FnMut(usize),
    on_estimate: &mut dyn FnMut(&Estimate),
) -> Result<RunOutput, RunError> {
    let began = Instant::now();
    let calibration = &config.calibration;
    let mut passes = Vec::new();
    let mut from = *extrinsics;
    loop {
        let mut out = run_pass(records, config, &from, start, progress, on_estimate)?;
        passes.push(CalibrationPass::judged(from, &out.final_extrinsics, out.final_extrinsics_sigmas, calibration));
        if !run_again(&passes, calibration) {
            out.passes = passes;
            out.wall_s = began.elapsed().as_secs_f64();
            return Ok(out);
        }
        from = out.final_extrinsics;
    }
}

/// One run over `records` from the extrinsics `extrinsics` (its wall time is the caller's).
fn run_pass(
    records: &[Record],
    config: &RioConfig,
    extrinsics: &Extrinsics,
    start: Start,
    progress: &mut dyn FnMut(usize),
    on_estimate: &mut dyn FnMut(&Estimate),
) -> Result<RunOutput, RunError> {
    let RestStart { init, first: first_imu, rest } = initial_state(records, start, &config.imu)?;
    // The same streaming interface a flight stack uses (rio::online); with the default
    // `[online] max_scan_delay_s = 0` its output is the filter's own state.
    let mut est = OnlineEstimator::over_recording(config.clone(), &init, first_imu, extrinsics)?;
    est.filter_mut().started_at_rest(&rest);
    let mut out = RunOutput::starting_at(*extrinsics);
    // The recording is all there: each scan goes to the estimator as early as its
    // measurement may lie before its stamp (`[time_offset]`), and waits there until the
    // IMU reaches its measurement time.
    let lookahead_ns = (config.time_offset.lookahead_s() * 1e9).round() as i64;
    let mut scans = records.iter().filter_map(|r| match r {
        Record::Radar(scan) if scan.t > first_imu.t => Some(scan),
        _ => None,
    });
    let mut next_scan = scans.next();
    let has_baro = records.iter().any(|r| matches!(r, Record::Baro(_)));
    let baro = match config.barometer.enabled && has_baro {
        true => Some(est.filter_mut().add_sensor_stage(BarometerStage::new(config.barometer.clone()))?),
        false => None,
    };
    // The samples after each one, for the window a scan's acceleration is averaged over.
    let imu: Vec<ImuSample> =
        records.iter().filter_map(|r| if let Record::Imu(s) = r { Some(*s) } else { None }).collect();
    let mut imu_seen = 0;
    for (i, r) in records.iter().enumerate() {
        if i % PROGRESS_EVERY == 0 {
            progress(i);
        }
        imu_seen += matches!(r, Record::Imu(_)) as usize;
        match r {
            Record::Imu(s) if s.t > first_imu.t => {
                while let Some(scan) = next_scan.filter(|scan| scan.t.0 - lookahead_ns <= s.t.0) {
                    est.push_scan(scan.clone());
                    next_scan = scans.next();
                }
                out.scans.extend(est.push_imu_seeing(*s, &imu[imu_seen..])?);
                out.samples.extend(est.filter_mut().take_sample_reports());
                out.imu_steps += 1;
                let latest = est.latest();
                if latest.t != s.t {
                    continue; // the sample was skipped (the warning says why)
                }
                let estimate = est.estimate();
                on_estimate(&estimate);
                out.estimates.push(estimate);
            }
            Record::Baro(b) if b.t > first_imu.t => {
                if let Some(handle) = &baro {
                    est.push_sample(handle, b.t, *b);
                }
            }
            _ => {}
        }
    }
    for scan in next_scan.into_iter().chain(scans) {
        est.push_scan(scan.clone());
    }
    out.scans.extend(est.flush()?);
    out.samples.extend(est.filter_mut().take_sample_reports());
    progress(records.len());
    out.final_extrinsics = est.filter().extrinsics();
    out.final_extrinsics_sigmas = est.filter().extrinsics_sigmas();
    out.warnings = est.take_warnings();
    out.timing = est.filter().timing().clone();
    Ok(out)
}

/// Position errors of estimates against ground truth (nearest truth sample within 5 ms).
pub fn position_errors(estimates: &[Estimate], truth: &[StampedPose]) -> Vec<(Time, nalgebra::Vector3<f64>)> {
    let mut out = Vec::new();
    let mut j = 0;
    for e in estimates {
        while j + 1 < truth.len() && truth[j + 1].t <= e.t {
            j += 1;
        }
        let best = [j, (j + 1).min(truth.len().saturating_sub(1))]
            .into_iter()
            .filter_map(|k| truth.get(k))
            .min_by_key(|g| (g.t.0 - e.t.0).abs());
        if let Some(g) = best {
            if (g.t.0 - e.t.0).abs() <= 5_000_000 {
                out.push((e.t, e.state.p - g.position));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_say_whose_fault_they_are() {
        let config = RioConfig::default();
        let start = Start::Rest { reference: None };
        let err = run(&[], &config, &Extrinsics::identity(), start).err().expect("no IMU, no run");
        assert!(matches!(err, RunError::NoImu) && err.is_bad_input(), "{err}");
        let moving: Vec<Record> = (0..400)
            .map(|k| {
                let t = Time::from_nanos(1_000_000_000 + k * 5_000_000);
                let s = k as f64 * 0.005;
                Record::Imu(ImuSample {
                    t,
                    accel: Vector3::new(3.0 * (7.0 * s).sin(), 0.0, 9.81),
                    gyro: Vector3::new(0.0, 0.0, 1.0 + (3.0 * s).cos()),
                })
            })
            .collect();
        let err = run(&moving, &config, &Extrinsics::identity(), start).err().expect("no rest, no start");
        assert!(matches!(err, RunError::Start(_)) && err.is_bad_input(), "{err}");
        let failed = RunError::Estimator(eskf::FilterError::NonFinite("a covariance entry".into()));
        assert!(!failed.is_bad_input());
    }
}
