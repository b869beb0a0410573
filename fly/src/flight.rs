//! The closed loop: rigid-body physics at 1 kHz, the IMU (200 Hz, jittered) and the radar
//! (15 Hz, the simulator's [`RadarModel`]) measuring the true state, faults between the
//! radar and the estimator, and the controller fed only by the estimator's output.
//!
//! Events (physics ticks, IMU samples, radar scans) are kept in integer nanoseconds, and
//! the physics steps up to each event exactly, so a jittered IMU sample sees the state at
//! its own instant.

use super::controller::{ControlState, Controller, Gains, Setpoint};
use super::error::{FlyConfigError, FlyError};
use super::faults::{FaultConfig, FaultInjector, ScanFate};
use super::mission::{LandingConfig, Mission, Phase};
use super::observer::{Observer, StateEstimate};
use super::quadrotor::{MotorCommand, Quadrotor, QuadrotorParams};
use eskf::Time;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rio::RioConfig;
use rio_batch::EstimatorNoise;
use rio_sim::error::Section;
use rio_sim::rng::{item_seed, stream_seed, SimRng, Stream};
use rio_sim::{RadarModel, SimConfig, World};
use sensors::trajectory::NoisyImu;
use sensors::{Extrinsics, ImuNoise, RadarScan};
use std::collections::VecDeque;

/// Everything that defines one closed-loop mission; the same value gives the same flight.
#[derive(Clone, Debug)]
pub struct FlyConfig {
    /// Seed of the world, the sensor noise and the faults.
    pub seed: u64,
    /// World, radar, IMU and mission pattern (its scenario and seed are not used; the
    /// radar's own `drop_probability` is replaced by `faults`).
    pub sim: SimConfig,
    pub quadrotor: QuadrotorParams,
    pub gains: Gains,
    pub landing: LandingConfig,
    pub faults: FaultConfig,
    pub estimator: RioConfig,
    /// `estimator`'s own noise settings (the default), or the simulated sensors' noise (a
    /// consistency reference); either way told the radar's aliasing limit, as `rio run` does
    /// for simulated data.
    pub estimator_noise: EstimatorNoise,
    /// How late a scan may reach the estimator and still be fused at its time, s.
    pub max_scan_delay_s: f64,
    pub physics_rate_hz: f64,
    /// IMU samples at rest used to initialise the estimator, s from the start.
    pub init_after_s: f64,
    /// Stop the flight early after this many seconds (short test flights).
    pub stop_after_s: Option<f64>,
}

impl Default for FlyConfig {
    fn default() -> Self {
        FlyConfig {
            seed: 1,
            sim: SimConfig::default(),
            quadrotor: QuadrotorParams::default(),
            gains: Gains::default(),
            landing: LandingConfig::default(),
            faults: FaultConfig::default(),
            estimator: RioConfig::default(),
            estimator_noise: EstimatorNoise::Defaults,
            max_scan_delay_s: 0.1,
            physics_rate_hz: 1000.0,
            init_after_s: 2.0,
            stop_after_s: None,
        }
    }
}

impl FlyConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FlyConfigError> {
        self.sim.validate()?;
        self.quadrotor.validate()?;
        self.gains.validate()?;
        self.landing.validate()?;
        self.faults.validate()?;
        let s = Section("");
        let rate = self.physics_rate_hz;
        s.check((100.0..=100_000.0).contains(&rate), "physics_rate_hz", "in [100, 100000]", rate)?;
        let imu = self.sim.imu.rate_hz;
        s.check(rate >= imu, "physics_rate_hz", format!("at least the IMU rate ({imu} Hz)"), rate)?;
        let delay = self.max_scan_delay_s;
        s.check(delay.is_finite() && (0.0..=2.0).contains(&delay), "max_scan_delay_s", "in [0, 2] s", delay)?;
        let (init, rest) = (self.init_after_s, self.sim.mission.rest_s);
        let before_takeoff = format!("at least 0.5 s and end 0.2 s before take-off (mission.rest_s = {rest} s)");
        s.check(init >= 0.5 && init + 0.2 <= rest, "init_after_s", before_takeoff, init)?;
        if let Some(stop) = self.stop_after_s {
            let after = format!("after init_after_s ({init} s)");
            s.check(stop.is_finite() && stop > init, "stop_after_s", after, stop)?;
        }
        Ok(())
    }
}

/// One row of the flight log, at each IMU sample.
#[derive(Clone, Copy, Debug)]
pub struct LogRow {
    /// Seconds from the start.
    pub t: f64,
    pub phase: Phase,
    pub true_p: Vector3<f64>,
    pub true_q: UnitQuaternion<f64>,
    pub true_v: Vector3<f64>,
    /// The estimator's output the controller used (None before initialisation).
    pub estimate: Option<StateEstimate>,
    pub setpoint: Setpoint,
    /// Collective thrust asked for, N (0 when disarmed or idle).
    pub thrust: f64,
}

/// How the flight ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Took off, flew every waypoint, landed and disarmed.
    Completed,
    /// Stopped early on purpose (`stop_after_s`).
    Stopped,
    /// The landing was not detected in time.
    LandingTimeout,
    /// Lost control: the reason.
    Crashed(String),
}

impl Outcome {
    pub fn is_success(&self) -> bool {
        matches!(self, Outcome::Completed | Outcome::Stopped)
    }

    pub fn describe(&self) -> String {
        match self {
            Outcome::Completed => "completed".into(),
            Outcome::Stopped => "stopped early".into(),
            Outcome::LandingTimeout => "landing timed out".into(),
            Outcome::Crashed(why) => format!("crashed: {why}"),
        }
    }
}

/// Counters of one flight.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlightStats {
    pub imu_samples: usize,
    pub imu_interval_min_s: f64,
    pub imu_interval_max_s: f64,
    pub scans_generated: usize,
    pub scans_dropped_random: usize,
    pub scans_dropped_burst: usize,
    /// Scans with no detection (nothing to deliver).
    pub scans_empty: usize,
    /// Delivered before the estimator started (on the ground, not used).
    pub scans_before_init: usize,
    pub scans_delivered: usize,
    /// Delivered after the fusion horizon: discarded by the estimator.
    pub scans_too_late: usize,
    pub scans_fused: usize,
    pub max_delivery_delay_s: f64,
    pub max_tilt_deg: f64,
    /// Vertical speed at the final touch-down, m/s.
    pub touchdown_speed_m_s: Option<f64>,
    /// When the landing detector disarmed, s.
    pub landed_at_s: Option<f64>,
    pub estimator_warnings: usize,
}

/// A flown mission.
pub struct FlightResult {
    pub seed: u64,
    pub outcome: Outcome,
    pub log: Vec<LogRow>,
    pub stats: FlightStats,
    pub mission: Mission,
    pub true_extrinsics: Extrinsics,
    pub final_extrinsics: Option<Extrinsics>,
    /// Wall time, s.
    pub wall_s: f64,
}

/// Seed stream of the faults (beside the simulator's world, flight, IMU and radar streams).
const FAULT_STREAM_SALT: u64 = 0x6661_756c_7473; // "faults"

/// Tilt beyond which the flight counts as lost, deg.
const CRASH_TILT_DEG: f64 = 70.0;
/// Motors spin up to idle this long before take-off, s.
const ARM_LEAD_S: f64 = 1.0;
/// The integrator runs from this long after take-off (clear of the ground), s.
const INTEGRATOR_DELAY_S: f64 = 1.5;

/// Flies one mission; `progress(seconds_flown)` is called about once per simulated second.
/// Errors are bad settings or an estimator failure; losing the vehicle is an [`Outcome`].
pub fn fly(cfg: &FlyConfig, progress: &mut dyn FnMut(f64)) -> Result<FlightResult, FlyError> {
    cfg.validate()?;
    let began = std::time::Instant::now();
    let mission = Mission::new(&cfg.sim.mission, &cfg.landing)?;
    let seed = cfg.seed;
    let world = World::generate(&cfg.sim.world, stream_seed(seed, Stream::World));
    let m = &cfg.sim.radar.mounting;
    let [qx, qy, qz, qw] = m.rotation_xyzw;
    let extrinsics = Extrinsics {
        translation: Vector3::from(m.translation_m),
        rotation: UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz)),
    };
    let radar_cfg = cfg.sim.effective_radar();
    let radar = RadarModel::new(&radar_cfg);
    let radar_seed = stream_seed(seed, Stream::Radar);
    let imu_cfg = cfg.sim.effective_imu();
    let mut imu = {
        // As the open-loop simulator draws them: initial biases, then the noise stream.
        let mut rng = SimRng::new(stream_seed(seed, Stream::Imu));
        if imu_cfg.noise_free {
            NoisyImu::new(ImuNoise::zero(), Vector3::zeros(), Vector3::zeros(), rng.next_seed())
        } else {
            let mut draw = |sigma: f64| Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma;
            let b_a = draw(imu_cfg.accel_bias_sigma_m_s2);
            let b_g = draw(imu_cfg.gyro_bias_sigma_rad_s);
            NoisyImu::new(imu_cfg.noise, b_a, b_g, rng.next_seed())
        }
    };
    let mut faults = FaultInjector::new(cfg.faults.clone(), stream_seed(seed ^ FAULT_STREAM_SALT, Stream::Radar));
    let estimator_cfg = cfg.estimator_noise.apply(&cfg.sim, cfg.estimator.clone());

    let start_wp = mission.waypoints[0];
    // The take-off pad is the ground, at the mission's start.
    let params = QuadrotorParams { ground_z_m: start_wp.position.z, ..cfg.quadrotor.clone() };
    let mut quad = Quadrotor::on_ground(params, start_wp.position, start_wp.yaw)?;
    let mut controller = Controller::new(cfg.gains.clone(), &cfg.quadrotor)?;
    let room_lo = Vector3::from(cfg.sim.world.room_min_m);
    let room_hi = room_lo + Vector3::from(cfg.sim.world.room_size_m);

    let ns = |s: f64| (s * 1e9).round() as i64;
    let phys_ns = ns(1.0 / cfg.physics_rate_hz);
    let imu_nominal_s = 1.0 / imu_cfg.rate_hz;
    let scan_time_ns = |k: u64| ns(k as f64 / radar_cfg.rate_hz);
    let end_ns = ns(cfg.stop_after_s.map_or(mission.deadline(), |s| s.min(mission.deadline())));
    let init_ns = ns(cfg.init_after_s);

    let mut stats = FlightStats { imu_interval_min_s: f64::INFINITY, ..FlightStats::default() };
    let mut log: Vec<LogRow> = Vec::new();
    let mut rest_samples = Vec::new();
    let mut observer: Option<Observer> = None;
    let mut deliveries: VecDeque<(i64, RadarScan)> = VecDeque::new();
    let (mut t_ns, mut next_phys, mut next_imu, mut scan_k) = (0i64, phys_ns, 0i64, 1u64);
    let mut last_imu_ns: Option<i64> = None;
    let mut last_control_ns: Option<i64> = None;
    let mut thrust_low_since: Option<f64> = None;
    let mut landed_at: Option<f64> = None;
    let mut landed_setpoint: Option<Setpoint> = None;
    let mut outcome = None;
    // Integrals of the specific force and body rate since the last IMU sample, and their span.
    let mut imu_window: Option<(Vector3<f64>, Vector3<f64>, f64)> = None;
    let mut next_progress = 1.0;

    while outcome.is_none() {
        let t = t_ns as f64 * 1e-9;
        if t_ns == scan_time_ns(scan_k) {
            stats.scans_generated += 1;
            // One generator per scan, as the open-loop simulator: drops never shift later draws.
            let mut rng = SimRng::new(item_seed(radar_seed, scan_k));
            let fate = faults.scan(t, radar_cfg.rate_hz);
            let kin = quad.kinematics();
            let world_from_imu = Isometry3::from_parts(Translation3::from(kin.p), kin.q);
            let world_from_radar = world_from_imu * extrinsics.isometry();
            let v_imu = kin.q.inverse_transform_vector(&kin.v) + kin.w.cross(&extrinsics.translation);
            let v_radar = extrinsics.rotation.inverse_transform_vector(&v_imu);
            let out = radar.scan(Time(t_ns), &world, &world_from_radar, &v_radar, &mut rng);
            match fate {
                ScanFate::DroppedRandom => stats.scans_dropped_random += 1,
                ScanFate::DroppedBurst => stats.scans_dropped_burst += 1,
                ScanFate::Delivered { .. } if out.scan.points.is_empty() => stats.scans_empty += 1,
                ScanFate::Delivered { delay_s } => {
                    let at = t_ns + ns(delay_s);
                    let pos = deliveries.iter().position(|(d, _)| *d > at).unwrap_or(deliveries.len());
                    deliveries.insert(pos, (at, out.scan));
                }
            }
            scan_k += 1;
        }
        if t_ns == next_imu {
            // The IMU reports the mean specific force and rate over its interval (its
            // anti-aliasing), so a touch-down impulse reaches the estimator as the
            // velocity change it is, not as a spike between two samples.
            let ideal = match imu_window.take() {
                Some((f_dt, w_dt, span)) if span > 0.0 => {
                    sensors::ImuSample { t: Time(t_ns), accel: f_dt / span, gyro: w_dt / span }
                }
                _ => quad.kinematics().ideal_sample(Time(t_ns)),
            };
            imu_window = Some((Vector3::zeros(), Vector3::zeros(), 0.0));
            let sample = imu.corrupt(&ideal, imu_nominal_s);
            stats.imu_samples += 1;
            if let Some(prev) = last_imu_ns {
                let dt = (t_ns - prev) as f64 * 1e-9;
                stats.imu_interval_min_s = stats.imu_interval_min_s.min(dt);
                stats.imu_interval_max_s = stats.imu_interval_max_s.max(dt);
            }
            last_imu_ns = Some(t_ns);
            while deliveries.front().is_some_and(|(d, _)| *d <= t_ns) {
                let (d, scan) = deliveries.pop_front().expect("front exists");
                stats.max_delivery_delay_s = stats.max_delivery_delay_s.max((d - scan.t.0) as f64 * 1e-9);
                match observer.as_mut() {
                    Some(o) => {
                        stats.scans_delivered += 1;
                        o.push_scan(scan);
                    }
                    None => stats.scans_before_init += 1,
                }
            }
            match observer.as_mut() {
                Some(o) => o.push_imu(sample)?,
                None => {
                    rest_samples.push(sample);
                    if t_ns >= init_ns {
                        let o = Observer::from_rest(
                            &estimator_cfg,
                            &rest_samples,
                            start_wp.position,
                            start_wp.yaw,
                            &extrinsics,
                            cfg.max_scan_delay_s,
                        )?;
                        // Feed the rest samples after the initialisation instant.
                        let mut o = o;
                        let t0 = o.start_time();
                        for s in rest_samples.iter().filter(|s| s.t > t0) {
                            o.push_imu(*s)?;
                        }
                        observer = Some(o);
                    }
                }
            }
            let estimate = observer.as_ref().map(|o| o.latest());
            let phase = mission.phase(t);
            let setpoint = match (phase, landed_setpoint) {
                (Phase::Ground, _) => Setpoint::hold(start_wp.position, start_wp.yaw),
                // Disarmed on the ground: the last setpoint stays (for the log).
                (_, Some(sp)) => sp,
                _ => mission.setpoint(t),
            };
            let mut thrust = 0.0;
            let command = match (phase, landed_at, estimate) {
                (_, Some(_), _) => MotorCommand::Disarmed,
                (Phase::Ground, _, _) if t >= mission.takeoff_time() - ARM_LEAD_S => MotorCommand::Idle,
                (Phase::Ground, _, _) => MotorCommand::Disarmed,
                (_, None, None) => return Err(FlyError::NotStarted),
                (_, None, Some(e)) => {
                    let x = ControlState { p: e.state.p, v: e.state.v, q: e.state.q, w: e.angular_velocity };
                    let dt = last_control_ns.map_or(imu_nominal_s, |p| (t_ns - p) as f64 * 1e-9);
                    last_control_ns = Some(t_ns);
                    let integrate = phase == Phase::Flying && t > mission.takeoff_time() + INTEGRATOR_DELAY_S;
                    let out = controller.update(&setpoint, &x, dt, integrate);
                    thrust = out.thrust;
                    if phase == Phase::Landing {
                        // Landing detector: the ground carries the vehicle once the thrust
                        // asked for stays well below its weight.
                        if out.thrust < cfg.landing.landed_thrust_share * quad.params.weight() {
                            let since = *thrust_low_since.get_or_insert(t);
                            if t - since >= cfg.landing.detect_s {
                                landed_at = Some(t);
                                landed_setpoint = Some(setpoint);
                            }
                        } else {
                            thrust_low_since = None;
                        }
                    }
                    if landed_at.is_some() {
                        MotorCommand::Disarmed
                    } else {
                        out.command
                    }
                }
            };
            quad.command(command);
            log.push(LogRow { t, phase, true_p: quad.p, true_q: quad.q, true_v: quad.v, estimate, setpoint, thrust });
            stats.max_tilt_deg = stats.max_tilt_deg.max(quad.tilt().to_degrees());
            next_imu += ns(faults.imu_interval(imu_nominal_s)).max(1);
        }
        // Checks at every tick.
        if !(quad.p.iter().chain(quad.v.iter()).all(|x| x.is_finite())) {
            outcome = Some(Outcome::Crashed("the state is not finite".into()));
        } else if quad.tilt().to_degrees() > CRASH_TILT_DEG {
            outcome = Some(Outcome::Crashed(format!("tilted beyond {CRASH_TILT_DEG} deg at {t:.2} s")));
        } else if (0..3).any(|k| quad.p[k] < room_lo[k] || quad.p[k] > room_hi[k]) {
            // Through a wall, the floor or the ceiling.
            outcome = Some(Outcome::Crashed(format!("left the room at {t:.2} s")));
        } else if landed_at.is_some_and(|l| t >= l + cfg.landing.settle_s) {
            outcome = Some(Outcome::Completed);
        } else if t_ns >= end_ns {
            let stopped_early = cfg.stop_after_s.is_some_and(|s| s < mission.deadline());
            outcome = Some(if stopped_early { Outcome::Stopped } else { Outcome::LandingTimeout });
        }
        if t >= next_progress {
            progress(t);
            next_progress += 1.0;
        }
        if outcome.is_some() {
            break;
        }
        let t_next = next_phys.min(next_imu).min(scan_time_ns(scan_k)).min(end_ns.max(t_ns + 1));
        let dt = (t_next - t_ns) as f64 * 1e-9;
        let (v_before, q_before) = (quad.v, quad.q);
        quad.step(dt);
        if let Some((f_dt, w_dt, span)) = imu_window.as_mut() {
            if dt > 0.0 {
                // Specific force from the step's velocity change and rate from its rotation
                // (body frame), contact impulses included: a touch-down that stops and levels
                // the vehicle reaches the gyroscope as the rotation it is.
                let a = (quad.v - v_before) / dt;
                *f_dt += quad.q.inverse_transform_vector(&(a - sensors::imu::GRAVITY)) * dt;
                *w_dt += (q_before.inverse() * quad.q).scaled_axis();
                *span += dt;
            }
        }
        t_ns = t_next;
        if t_ns >= next_phys {
            next_phys += phys_ns;
        }
    }
    stats.touchdown_speed_m_s = quad.last_touchdown_speed;
    stats.landed_at_s = landed_at;
    if stats.imu_interval_min_s.is_infinite() {
        stats.imu_interval_min_s = 0.0;
    }
    let final_extrinsics = observer.as_ref().map(|o| o.extrinsics());
    if let Some(o) = observer.as_mut() {
        stats.scans_too_late = o.too_late();
        stats.scans_fused = o.scans_fused();
        stats.estimator_warnings = o.take_warnings().len();
    }
    Ok(FlightResult {
        seed,
        outcome: outcome.unwrap_or(Outcome::LandingTimeout),
        log,
        stats,
        mission,
        true_extrinsics: extrinsics,
        final_extrinsics,
        wall_s: began.elapsed().as_secs_f64(),
    })
}
