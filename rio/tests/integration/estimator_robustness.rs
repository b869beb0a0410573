//! Robustness of the estimator against what real radars and computers do: empty and
//! all-clutter scans, dropped scans, radar outages, IMU gaps, duplicated and late scans,
//! non-finite points, and a scan before the first IMU sample. Every test drives the
//! estimator over a short simulated flight, checks after every IMU step that the state is
//! finite and after every scan that the covariance diagonal is finite and non-negative,
//! checks that the estimator said what it skipped, and bounds the final error against the
//! truth.

use nalgebra::Vector3;
use rio::{EstimatorWarning, RioConfig, RioEstimator, ScanReport};
use rio_sim::{simulate, Scenario, SimConfig, Simulation};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::{ImuSample, RadarPoint, RadarScan, Record, Time};

/// A random flight of about 30 s (3 s rest, ~24 s flying, 2 s hover): long enough to
/// show drift, short enough for the dev profile.
fn short_flight(seed: u64) -> SimConfig {
    let mut cfg = SimConfig::scenario(Scenario::Random, seed);
    cfg.random_flight.flight_s = 24.0;
    cfg.random_flight.hover_s = 2.0;
    cfg
}

fn sim(cfg: &SimConfig) -> Simulation {
    simulate(cfg).expect("the simulation config is valid")
}

/// Whether `w` says a scan was processed late (at the state's time).
fn is_late_scan(w: &EstimatorWarning) -> bool {
    matches!(w, EstimatorWarning::LateScan { .. })
}

/// What one drive of the estimator produced.
struct Outcome {
    reports: Vec<ScanReport>,
    warnings: Vec<EstimatorWarning>,
    /// Final position error, m.
    final_error: f64,
    /// Largest position error over the run, m, and when (s since the start).
    max_error: f64,
    max_error_at: f64,
    /// Flown path length, m.
    path: f64,
}

impl Outcome {
    fn drift(&self) -> f64 {
        self.final_error / self.path
    }

    /// Final drift under `bound` (a share of the path), and never lost on the way: the
    /// largest error stays under 10 % of the path (the undisturbed flight: 1.2 % and 4.3 %;
    /// this flight's error peaks mid-way and partly cancels on the way back).
    fn assert_tracking(&self, bound: f64) {
        assert!(self.drift() < bound, "final drift {:.2} % of the path", 100.0 * self.drift());
        assert!(self.max_error < 0.1 * self.path, "max error {:.3} m on a {:.1} m path", self.max_error, self.path);
    }

    fn print(&self, name: &str) {
        println!(
            "{name}: {} scans, final error {:.3} m ({:.2} % of {:.1} m), max error {:.3} m at {:.1} s, {} warnings, {} scan warnings",
            self.reports.len(),
            self.final_error,
            100.0 * self.drift(),
            self.path,
            self.max_error,
            self.max_error_at,
            self.warnings.len(),
            self.reports.iter().map(|r| r.warnings.len()).sum::<usize>()
        );
    }
}

fn assert_finite_state(s: &ImuState, at: Time) {
    let finite = s.p.iter().chain(s.v.iter()).chain(s.b_a.iter()).chain(s.b_g.iter()).all(|c| c.is_finite())
        && s.q.coords.iter().all(|c| c.is_finite());
    assert!(finite, "non-finite state at {at}: {s:?}");
}

fn assert_healthy_covariance(est: &mut RioEstimator, at: Time) {
    let diag = est.covariance().diagonal();
    if let Some(i) = diag.iter().position(|v| !v.is_finite() || *v < 0.0) {
        panic!("covariance diagonal entry {i} is {} at {at}", diag[i]);
    }
}

/// Drives a fresh estimator (default config, started at the true first pose) over
/// `records` in the given order (not re-sorted: tests inject disorder), checking its
/// health throughout, and measures the error against `sim`'s ground truth.
fn drive(sim: &Simulation, records: &[Record]) -> Outcome {
    let first = records.iter().find_map(|r| if let Record::Imu(s) = r { Some(*s) } else { None }).unwrap();
    let pose = sim.ground_truth[0];
    let state = ImuState { p: pose.position, q: pose.orientation, ..ImuState::default() };
    let init = init_from_state(first.t, state, &InitSigmas::default());
    let mut est = RioEstimator::new(RioConfig::default(), &init, first, &sim.extrinsics).unwrap();
    let mut reports = Vec::new();
    let (mut max_error, mut max_error_at) = (0.0, 0.0);
    let mut truth = sim.ground_truth.iter().peekable();
    for r in records {
        match r {
            Record::Imu(s) if s.t == first.t => {}
            Record::Imu(s) => {
                let new = est.push_imu(*s).expect("push_imu must degrade, not fail");
                if !new.is_empty() {
                    assert_healthy_covariance(&mut est, s.t);
                }
                reports.extend(new);
                let state = est.imu_state();
                assert_finite_state(&state, s.t);
                while truth.peek().is_some_and(|g| g.t < s.t) {
                    truth.next();
                }
                if let Some(g) = truth.peek().filter(|g| g.t == s.t) {
                    let e = (state.p - g.position).norm();
                    if e > max_error {
                        (max_error, max_error_at) = (e, since_start(sim, s.t));
                    }
                }
            }
            Record::Radar(scan) => est.push_scan(scan.clone()),
            Record::GroundTruth(_) | Record::Baro(_) => {}
        }
    }
    let last = sim.ground_truth.last().unwrap();
    assert_eq!(est.time(), last.t, "the estimator reached the end of the recording");
    let final_error = (est.imu_state().p - last.position).norm();
    est.covariance().check().expect("final covariance finite, symmetric, non-negative diagonal");
    Outcome {
        reports,
        warnings: est.take_warnings(),
        final_error,
        max_error,
        max_error_at,
        path: sim.stats.flight_length_m,
    }
}

/// The records without ground truth (the estimator ignores it anyway).
fn sensor_records(sim: &Simulation) -> Vec<Record> {
    sim.records().into_iter().filter(|r| !matches!(r, Record::GroundTruth(_))).collect()
}

/// Seconds since the start of the recording.
fn since_start(sim: &Simulation, t: Time) -> f64 {
    t.seconds_since(sim.start)
}

/// A small deterministic generator for injected clutter (SplitMix64).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        lo + (hi - lo) * (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` ghost points uniform over the field of view with Doppler uniform in +-2 m/s.
fn clutter(rng: &mut Rng, n: usize) -> Vec<RadarPoint> {
    (0..n)
        .map(|_| {
            let (r, az, el) =
                (rng.uniform(0.5, 9.5), rng.uniform(-55f64, 55.0).to_radians(), rng.uniform(-14f64, 14.0).to_radians());
            RadarPoint {
                position: r * Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()),
                doppler: rng.uniform(-2.0, 2.0),
                intensity: Some(rng.uniform(-3.0, 6.0)),
            }
        })
        .collect()
}

/// The reference: the undisturbed short flight. The other tests' bounds are a few
/// times its figures.
#[test]
fn reference_flight() {
    let sim = sim(&short_flight(3));
    let out = drive(&sim, &sensor_records(&sim));
    out.print("reference");
    out.assert_tracking(0.02);
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
}

#[test]
fn scans_without_points_are_reported_and_skipped() {
    let sim = sim(&short_flight(3));
    let mut emptied = 0;
    let records: Vec<Record> = sensor_records(&sim)
        .into_iter()
        .enumerate()
        .map(|(i, r)| match r {
            // Every third scan, plus everything in 2 s of the flight, arrives empty.
            Record::Radar(s) if i % 3 == 0 || (12.0..14.0).contains(&since_start(&sim, s.t)) => {
                emptied += 1;
                Record::Radar(RadarScan { t: s.t, points: Vec::new() })
            }
            r => r,
        })
        .collect();
    let out = drive(&sim, &records);
    out.print("empty scans");
    let empty: Vec<&ScanReport> = out.reports.iter().filter(|r| r.points_in == 0).collect();
    assert_eq!(empty.len(), emptied);
    assert!(empty.iter().all(|r| r.note("doppler").is_some()
        && r.updates("doppler").accepted == 0
        && r.updates("landmark").accepted == 0));
    out.assert_tracking(0.03);
}

#[test]
fn scans_of_pure_clutter_do_not_break_tracking() {
    let sim = sim(&short_flight(3));
    let mut rng = Rng(42);
    let mut replaced = Vec::new();
    let records: Vec<Record> = sensor_records(&sim)
        .into_iter()
        .map(|r| match r {
            // One scan in four is all clutter, as many points as the real scan had.
            Record::Radar(s) if rng.uniform(0.0, 1.0) < 0.25 => {
                replaced.push(s.t);
                Record::Radar(RadarScan { t: s.t, points: clutter(&mut rng, s.points.len().max(20)) })
            }
            r => r,
        })
        .collect();
    let out = drive(&sim, &records);
    out.print("clutter scans");
    let ghosts: Vec<&ScanReport> = out.reports.iter().filter(|r| replaced.contains(&r.t)).collect();
    let refused = ghosts.iter().filter(|r| r.note("doppler").is_some() || r.updates("doppler").rejected > 0).count();
    println!(
        "clutter scans: {} injected; RANSAC failed in {}, Doppler rows rejected in {refused}; landmark rows accepted {}, trail rows accepted {}",
        ghosts.len(),
        ghosts.iter().filter(|r| r.note("doppler").is_some()).count(),
        ghosts.iter().map(|r| r.updates("landmark").accepted).sum::<usize>(),
        ghosts.iter().map(|r| r.updates("trail").accepted).sum::<usize>(),
    );
    assert_eq!(ghosts.len(), replaced.len());
    // Random Dopplers have no consistent ego-velocity: RANSAC fails, or its chance
    // consensus is refused by the Doppler gate.
    assert!(refused as f64 >= 0.9 * ghosts.len() as f64, "{refused} of {} clutter scans refused", ghosts.len());
    out.assert_tracking(0.04);
}

fn with_drops(p: f64) -> Outcome {
    let mut cfg = short_flight(3);
    cfg.radar.drop_probability = p;
    let sim = sim(&cfg);
    let dropped = sim.stats.scans_dropped as f64 / sim.stats.scans_generated as f64;
    assert!((dropped - p).abs() < 0.05, "{dropped} dropped");
    let out = drive(&sim, &sensor_records(&sim));
    out.print(&format!("{:.0} % of scans dropped", 100.0 * p));
    out
}

#[test]
fn ten_percent_of_scans_dropped() {
    let out = with_drops(0.1);
    out.assert_tracking(0.02);
}

#[test]
fn half_of_the_scans_dropped() {
    let out = with_drops(0.5);
    // Measured 3.1 % here (the undisturbed flight 1.2 %): a bound on still tracking.
    out.assert_tracking(0.04);
}

#[test]
fn two_second_radar_outages() {
    let sim = sim(&short_flight(3));
    let outages = [(8.0, 10.0), (18.0, 20.0)];
    let in_outage = |t: Time| outages.iter().any(|&(a, b)| (a..b).contains(&since_start(&sim, t)));
    let records: Vec<Record> =
        sensor_records(&sim).into_iter().filter(|r| !matches!(r, Record::Radar(s) if in_outage(s.t))).collect();
    let out = drive(&sim, &records);
    out.print("radar outages");
    // Still tracking after the gaps: the last outage ends ~9 s before the end.
    out.assert_tracking(0.03);
    // Measured: 0.61 m, against 0.65 m for the undisturbed flight (whose largest error
    // is mid-flight, not in the outages): the outages add no lasting error.
    let reference = drive(&sim, &sensor_records(&sim));
    assert!(
        out.max_error < reference.max_error + 0.2,
        "max error {:.3} m, undisturbed {:.3} m",
        out.max_error,
        reference.max_error
    );
    // The estimator recovers: scans after each outage find static points and update.
    for &(_, end) in &outages {
        let after = out.reports.iter().find(|r| since_start(&sim, r.t) >= end).unwrap();
        assert!(after.note("doppler").is_none() && after.updates("doppler").accepted > 0, "{after:?}");
    }
}

#[test]
fn half_a_second_without_imu_samples() {
    let sim = sim(&short_flight(3));
    let gap = 12.0..12.5;
    let records: Vec<Record> = sensor_records(&sim)
        .into_iter()
        .filter(|r| !matches!(r, Record::Imu(s) if gap.contains(&since_start(&sim, s.t))))
        .collect();
    let out = drive(&sim, &records);
    out.print("IMU gap");
    assert!(out.warnings.iter().any(|w| matches!(w, EstimatorWarning::ImuGap { .. })), "{:?}", out.warnings);
    // The scans inside the gap are still processed (at interpolated IMU samples).
    let in_gap = out.reports.iter().filter(|r| gap.contains(&since_start(&sim, r.t))).count();
    assert!(in_gap >= 6, "{in_gap} scans in the gap");
    out.assert_tracking(0.03);
}

#[test]
fn duplicated_scans() {
    let sim = sim(&short_flight(3));
    let records: Vec<Record> = sensor_records(&sim)
        .into_iter()
        .enumerate()
        .flat_map(|(i, r)| match r {
            // Some scans twice in a row, as a driver re-sending its last frame.
            Record::Radar(ref s) if i % 4 == 1 => vec![r.clone(), Record::Radar(s.clone())],
            r => vec![r],
        })
        .collect();
    let out = drive(&sim, &records);
    out.print("duplicated scans");
    assert!(out.reports.windows(2).any(|w| w[0].t == w[1].t));
    out.assert_tracking(0.03);
}

#[test]
fn late_and_out_of_order_scans() {
    let sim = sim(&short_flight(3));
    let mut records = sensor_records(&sim);
    // Deliver one scan in five 4 IMU samples (20 ms) late, and re-send one scan in
    // twenty 0.5 s after its time: both are older than the state when they arrive.
    let mut late = 0;
    let mut i = 0;
    let mut scan_no = 0;
    while i < records.len() {
        if let Record::Radar(s) = &records[i] {
            scan_no += 1;
            if scan_no % 5 == 0 && i + 5 < records.len() {
                let r = records.remove(i);
                records.insert(i + 5, r);
                late += 1;
                i += 6;
                continue;
            }
            if scan_no % 20 == 3 {
                let (again, t) = (Record::Radar(s.clone()), s.t);
                let at = records
                    .iter()
                    .position(|r| matches!(r, Record::Imu(m) if m.t.seconds_since(t) > 0.5))
                    .unwrap_or(records.len());
                records.insert(at, again);
                late += 1;
            }
        }
        i += 1;
    }
    let out = drive(&sim, &records);
    out.print("late scans");
    let warned = out.reports.iter().filter(|r| r.warnings.iter().any(is_late_scan)).count();
    assert!(warned >= late * 9 / 10, "{warned} late-scan warnings for {late} late scans");
    out.assert_tracking(0.04);
}

#[test]
fn non_finite_points_are_filtered() {
    let sim = sim(&short_flight(3));
    let bad = [
        RadarPoint { position: Vector3::new(f64::NAN, 0.0, 0.0), doppler: 0.1, intensity: None },
        RadarPoint { position: Vector3::new(2.0, 0.1, -0.2), doppler: f64::NAN, intensity: Some(10.0) },
        RadarPoint { position: Vector3::new(f64::INFINITY, 1.0, 0.0), doppler: 0.0, intensity: None },
        RadarPoint { position: Vector3::new(3.0, 0.0, 0.0), doppler: f64::NEG_INFINITY, intensity: None },
        RadarPoint { position: Vector3::new(3.0, 0.5, 0.1), doppler: -0.2, intensity: Some(f64::NAN) },
    ];
    let records: Vec<Record> = sensor_records(&sim)
        .into_iter()
        .map(|r| match r {
            Record::Radar(mut s) => {
                // Spread through the list (drivers put them anywhere).
                for (k, p) in bad.iter().enumerate() {
                    s.points.insert((k * 7).min(s.points.len()), *p);
                }
                Record::Radar(s)
            }
            r => r,
        })
        .collect();
    let out = drive(&sim, &records);
    out.print("non-finite points");
    assert!(out.reports.iter().all(|r| r.preprocess.non_finite == bad.len()));
    let dropped = EstimatorWarning::NonFinitePointsDropped { count: bad.len() };
    assert!(out.reports.iter().all(|r| r.warnings.contains(&dropped)));
    let reference = drive(&sim, &sensor_records(&sim));
    assert!(
        (out.final_error - reference.final_error).abs() < 1e-9,
        "filtered points must not change the result: {} vs {}",
        out.final_error,
        reference.final_error
    );
}

#[test]
fn radar_scan_before_the_first_imu_sample() {
    let mut cfg = short_flight(3);
    cfg.start_time_s = 100.0;
    let sim = sim(&cfg);
    let mut records = sensor_records(&sim);
    // Two scans 100 ms and 30 ms before the first IMU sample, copies of the first real one.
    let first = sim.scans[0].clone();
    for dt in [0.03, 0.1] {
        let t = Time::from_secs_f64(cfg.start_time_s - dt);
        records.insert(0, Record::Radar(RadarScan { t, points: first.points.clone() }));
    }
    let out = drive(&sim, &records);
    out.print("scans before the first IMU sample");
    let early: Vec<&ScanReport> = out.reports.iter().filter(|r| r.t < sim.start).collect();
    assert_eq!(early.len(), 2);
    assert!(early.iter().all(|r| r.warnings.iter().any(is_late_scan)));
    out.assert_tracking(0.03);
}

/// The estimator on its own, without a stream: a scan queued before any IMU sample
/// reached it, and an IMU sample older than the state.
#[test]
fn direct_api_edge_cases() {
    let sim = sim(&short_flight(3));
    let first = sim.imu[0];
    let state = ImuState { p: sim.ground_truth[0].position, q: sim.ground_truth[0].orientation, ..ImuState::default() };
    let init = init_from_state(first.t, state, &InitSigmas::default());
    let mut est = RioEstimator::new(RioConfig::default(), &init, first, &sim.extrinsics).unwrap();
    let before = Time(first.t.0 - 50_000_000);
    est.push_scan(RadarScan { t: before, points: sim.scans[0].points.clone() });
    est.push_scan(RadarScan { t: first.t, points: Vec::new() });
    let reports = est.push_imu(sim.imu[1]).unwrap();
    assert_eq!(reports.len(), 2);
    assert!(reports[0].warnings.iter().any(is_late_scan), "{:?}", reports[0]);
    assert!(reports[1].note("doppler").is_some());
    // An IMU sample that is not newer than the state is skipped with a warning.
    assert!(est.push_imu(sim.imu[0]).unwrap().is_empty());
    let warnings = est.take_warnings();
    assert_eq!(warnings, [EstimatorWarning::ImuNotAfter { t: sim.imu[0].t, last: sim.imu[1].t }]);
    assert_eq!(
        warnings[0].to_string(),
        format!("IMU sample at {} is not after {}: skipped", sim.imu[0].t, sim.imu[1].t)
    );
    // A non-finite IMU sample (a driver fault) is skipped with a warning, not an error,
    // and the next good sample propagates over the hole.
    let nan = ImuSample { accel: Vector3::new(0.0, f64::NAN, 9.8), ..sim.imu[2] };
    assert!(est.push_imu(nan).expect("a NaN sample degrades, it does not fail").is_empty());
    let warnings = est.take_warnings();
    assert_eq!(warnings, [EstimatorWarning::ImuNonFinite { t: sim.imu[2].t }]);
    assert_eq!(warnings[0].to_string(), format!("IMU sample at {} is non-finite: skipped", sim.imu[2].t));
    assert_eq!(est.time(), sim.imu[1].t);
    est.push_imu(sim.imu[3]).unwrap();
    assert_eq!(est.time(), sim.imu[3].t);
    assert_finite_state(&est.imu_state(), est.time());
    let now = est.time();
    assert_healthy_covariance(&mut est, now);
}
