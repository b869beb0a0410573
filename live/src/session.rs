//! The estimator's thread of `rio live`: IMU readings and radar scans from the input threads,
//! the start from the first rest, the estimator on the autopilot's clock, ODOMETRY out, and
//! what the output folder keeps.
//!
//! Everything runs on the autopilot's clock: IMU readings keep their stamps, a scan's host
//! stamp is moved by the clock offset ([`AutopilotClock`]), and the ODOMETRY sent back is
//! stamped in the time the autopilot knows.

use super::event::{HostClock, InputWarning, LiveEvent};
use super::status::{Phase, Status, Window};
use eskf::Time;
use rio::{OnlineEstimator, RioConfig};
use rio_batch::rerun::CalibrationPass;
use rio_batch::run::{start_from_rest, RestStart, RunOutput, REST_SEARCH_S};
use rio_mavlink::clock::AutopilotClock;
use rio_mavlink::udp::PacketSink;
use rio_mavlink::Bridge;
use sensors::{Extrinsics, ImuSample};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

/// The fusion horizon `rio live` uses when the configuration leaves it at the batch
/// default of 0: scans arrive tens of ms after their measurement (docs/live.md).
pub const DEFAULT_SCAN_DELAY_S: f64 = 0.1;
const SECOND_NS: i64 = 1_000_000_000;

/// What a session is given.
#[derive(Clone, Debug)]
pub struct SessionConfig {
    pub estimator: RioConfig,
    pub extrinsics: Extrinsics,
    /// Estimates kept for the output folder (and sent as ODOMETRY), per second.
    pub record_rate_hz: f64,
    /// Stop after this long (host time), else at the stop flag only.
    pub duration: Option<Duration>,
}

/// What a session leaves.
pub struct SessionOutcome {
    /// `None` when the filter never started (no rest found, no IMU).
    pub run: Option<RunOutput>,
    /// The last status.
    pub status: Status,
    pub scans_before_start: usize,
    /// The input threads' warnings, in the order they came (the estimator's are in `run`).
    pub input_warnings: Vec<InputWarning>,
}

/// Where the session is.
enum Stage {
    Waiting { imu: Vec<ImuSample>, why: Option<String> },
    Running(Box<OnlineEstimator>),
}

struct Session<'a, S: PacketSink> {
    config: SessionConfig,
    clock: HostClock,
    ap_clock: AutopilotClock,
    stage: Stage,
    bridge: Option<&'a mut Bridge<S>>,
    out: RunOutput,
    next_record: Option<Time>,
    newest_imu: Option<Time>,
    // Status.
    imu_times: Window,
    scan_times: Window,
    scan_ages: Window,
    doppler: Window,
    distance: Window,
    warnings: usize,
    last_warning: Option<String>,
    input_warnings: Vec<InputWarning>,
    scans_before_start: usize,
}

/// Runs until `stop` (or the configured duration), taking events from `rx`; calls `on_status`
/// once a second. ODOMETRY goes out through `bridge` at the record rate.
pub fn run_session<S: PacketSink>(
    mut config: SessionConfig,
    clock: HostClock,
    rx: Receiver<LiveEvent>,
    stop: &AtomicBool,
    bridge: Option<&mut Bridge<S>>,
    on_status: &mut dyn FnMut(&Status),
) -> eskf::Result<SessionOutcome> {
    if config.estimator.online.max_scan_delay_s == 0.0 {
        config.estimator.online.max_scan_delay_s = DEFAULT_SCAN_DELAY_S;
    }
    let began = Instant::now();
    let out = RunOutput::starting_at(config.extrinsics);
    let mut s = Session {
        config,
        clock,
        ap_clock: AutopilotClock::new(),
        stage: Stage::Waiting { imu: Vec::new(), why: None },
        bridge,
        out,
        next_record: None,
        newest_imu: None,
        imu_times: Window::default(),
        scan_times: Window::default(),
        scan_ages: Window::default(),
        doppler: Window::default(),
        distance: Window::default(),
        warnings: 0,
        last_warning: None,
        input_warnings: Vec::new(),
        scans_before_start: 0,
    };
    let mut next_status = began + Duration::from_secs(1);
    while !stop.load(Ordering::Relaxed) && s.config.duration.is_none_or(|d| began.elapsed() < d) {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(event) => s.on_event(event)?,
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if Instant::now() >= next_status {
            on_status(&s.status(began));
            next_status += Duration::from_secs(1);
        }
    }
    let status = s.status(began);
    s.finish(began)?;
    let run = matches!(s.stage, Stage::Running(_)).then_some(s.out);
    Ok(SessionOutcome { run, status, scans_before_start: s.scans_before_start, input_warnings: s.input_warnings })
}

impl<S: PacketSink> Session<'_, S> {
    fn on_event(&mut self, event: LiveEvent) -> eskf::Result<()> {
        match event {
            LiveEvent::Imu { sample, received_ns } => {
                self.ap_clock.on_reading(sample.t.0, received_ns);
                self.imu_times.push(received_ns, 1.0);
                self.newest_imu = Some(sample.t);
                self.on_imu(sample)?;
            }
            LiveEvent::TimesyncReply { tc1, ts1, received_ns } => {
                self.ap_clock.on_timesync_reply(tc1, ts1, received_ns);
            }
            LiveEvent::Scan { mut scan } => {
                let now = self.clock.now_ns();
                self.scan_times.push(now, 1.0);
                let (Some(t), Stage::Running(est)) = (self.ap_clock.to_autopilot(scan.t.0), &mut self.stage) else {
                    self.scans_before_start += 1;
                    return Ok(());
                };
                scan.t = Time(t);
                if let Some(newest) = self.newest_imu {
                    self.scan_ages.push(now, newest.seconds_since(scan.t) * 1e3);
                }
                est.push_scan(scan);
            }
            LiveEvent::Warning { input, text } => {
                self.warnings += 1;
                let warning = InputWarning { input, text };
                self.last_warning = Some(warning.to_string());
                self.input_warnings.push(warning);
            }
        }
        Ok(())
    }

    fn on_imu(&mut self, sample: ImuSample) -> eskf::Result<()> {
        let est = match &mut self.stage {
            Stage::Waiting { imu, why } => {
                imu.push(sample);
                if let Some(est) = try_start(&self.config, imu, why)? {
                    self.stage = Stage::Running(Box::new(est));
                }
                return Ok(());
            }
            Stage::Running(est) => est,
        };
        let reports = est.push_imu(sample)?;
        self.out.imu_steps += 1;
        let now = self.clock.now_ns();
        for r in &reports {
            self.doppler.push(now, f64::from(u8::from(r.updates("doppler").accepted > 0)));
            let distance = r.updates("trail").accepted + r.updates("landmark").accepted;
            self.distance.push(now, f64::from(u8::from(distance > 0)));
        }
        self.out.scans.extend(reports);
        if est.latest().t != sample.t || self.next_record.is_some_and(|due| sample.t < due) {
            return Ok(());
        }
        let period = Time((1e9 / self.config.record_rate_hz).round() as i64);
        self.next_record = Some(Time(sample.t.0 + period.0));
        let estimate = est.estimate();
        if let Some(b) = self.bridge.as_mut() {
            b.on_estimate(&estimate, Some(sample.gyro));
        }
        self.out.estimates.push(estimate);
        Ok(())
    }

    fn status(&mut self, began: Instant) -> Status {
        let now = self.clock.now_ns();
        for (w, span) in [(&mut self.imu_times, 1), (&mut self.scan_times, 1), (&mut self.scan_ages, 1)] {
            w.trim(now, span * SECOND_NS);
        }
        self.doppler.trim(now, 10 * SECOND_NS);
        self.distance.trim(now, 10 * SECOND_NS);
        let phase = match &self.stage {
            Stage::Waiting { imu, .. } if imu.is_empty() => Phase::WaitingForImu,
            Stage::Waiting { why, .. } => Phase::WaitingForRest(why.clone().unwrap_or_else(|| "collecting".into())),
            Stage::Running(_) => Phase::Running,
        };
        Status {
            phase,
            elapsed_s: began.elapsed().as_secs_f64(),
            imu_hz: self.imu_times.len() as f64,
            radar_hz: self.scan_times.len() as f64,
            scan_age_ms: self.scan_ages.median(),
            doppler_pct: self.doppler.mean().map(|m| 100.0 * m),
            distance_pct: self.distance.mean().map(|m| 100.0 * m),
            clock: self.ap_clock.offset_ns().map(|(o, src)| (o as f64 / 1e6, src)),
            warnings: self.warnings,
            last_warning: self.last_warning.clone(),
        }
    }

    /// Fuses the scans still queued and fills in the run's totals.
    fn finish(&mut self, began: Instant) -> eskf::Result<()> {
        if let Stage::Running(est) = &mut self.stage {
            self.out.scans.extend(est.flush()?);
            self.out.final_extrinsics = est.filter().extrinsics();
            self.out.final_extrinsics_sigmas = est.filter().extrinsics_sigmas();
            self.out.timing = est.filter().timing().clone();
            self.out.warnings.extend(est.take_warnings());
            let (out, config) = (&mut self.out, &self.config);
            let pass = CalibrationPass::judged(
                config.extrinsics,
                &out.final_extrinsics,
                out.final_extrinsics_sigmas,
                &config.estimator.calibration,
            );
            out.passes = vec![pass];
        }
        self.out.wall_s = began.elapsed().as_secs_f64();
        Ok(())
    }
}

/// The estimator, once the readings so far hold a rest of the detector's length; else the
/// reason (in `why`), with the readings older than the search window dropped.
fn try_start(
    config: &SessionConfig,
    imu: &mut Vec<ImuSample>,
    why: &mut Option<String>,
) -> eskf::Result<Option<OnlineEstimator>> {
    let span = imu.last().unwrap().t.seconds_since(imu[0].t);
    if span < REST_SEARCH_S {
        return Ok(None);
    }
    match start_from_rest(imu, &config.estimator.imu, None) {
        Ok(RestStart { init, first, rest }) => {
            let mut est = OnlineEstimator::new(config.estimator.clone(), &init, first, &config.extrinsics)?;
            est.filter_mut().started_at_rest(&rest);
            for s in imu.iter().filter(|s| s.t > first.t) {
                est.push_imu(*s)?;
            }
            Ok(Some(est))
        }
        Err(e) => {
            *why = Some(e.to_string());
            // Search again from half a window on: the rest may begin later.
            let keep_from = imu[0].t.0 + (REST_SEARCH_S * 0.5e9) as i64;
            imu.retain(|s| s.t.0 >= keep_from);
            Ok(None)
        }
    }
}
