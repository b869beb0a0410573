//! The streaming interface (rio::OnlineEstimator, docs/flight-stack.md): late scans fused
//! at their own time, the output predicted through the fusion horizon, prediction to an
//! arbitrary time, and the processing budget.

use nalgebra::Vector3;
use rio::{EstimatorWarning, OnlineEstimator, RioConfig, ScanReport};
use rio_sim::{simulate, Scenario, SimConfig, Simulation};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::{ImuSample, RadarScan, Record, Time};

/// A random flight of about 15 s: long enough for trails and landmarks.
fn flight(seed: u64) -> Simulation {
    let mut cfg = SimConfig::scenario(Scenario::Random, seed);
    cfg.random_flight.flight_s = 12.0;
    cfg.random_flight.hover_s = 1.0;
    simulate(&cfg).expect("valid simulation config")
}

fn sensor_records(sim: &Simulation) -> Vec<Record> {
    sim.records().into_iter().filter(|r| !matches!(r, Record::GroundTruth(_))).collect()
}

fn estimator(sim: &Simulation, config: RioConfig) -> (OnlineEstimator, ImuSample) {
    let first = sim.imu[0];
    let pose = sim.ground_truth[0];
    let state = ImuState { p: pose.position, q: pose.orientation, ..ImuState::default() };
    let init = init_from_state(first.t, state, &InitSigmas::default());
    (OnlineEstimator::new(config, &init, first, &sim.extrinsics).expect("valid config"), first)
}

/// Everything one drive produced: the output after every IMU sample, the reports, the final state.
struct Drive {
    outputs: Vec<(Time, ImuState)>,
    reports: Vec<ScanReport>,
    last: ImuState,
}

fn drive(sim: &Simulation, records: &[Record], config: RioConfig) -> Drive {
    let (mut est, first) = estimator(sim, config);
    let mut out = Drive { outputs: Vec::new(), reports: Vec::new(), last: ImuState::default() };
    for r in records {
        match r {
            Record::Imu(s) if s.t > first.t => {
                out.reports.extend(est.push_imu(*s).unwrap());
                let latest = est.latest();
                assert_eq!(latest.t, s.t, "the output is at the newest IMU sample");
                out.outputs.push((s.t, latest.state));
            }
            Record::Radar(scan) => est.push_scan(scan.clone()),
            _ => {}
        }
    }
    out.reports.extend(est.flush().unwrap());
    out.last = est.latest().state;
    assert_eq!(est.too_late(), 0);
    out
}

fn delayed(delay_s: f64) -> RioConfig {
    let mut c = RioConfig::default();
    c.online.max_scan_delay_s = delay_s;
    c
}

/// The records with every scan delivered late by a different amount, from 0 to just under
/// `max_delay_s`: after the IMU samples older than its time plus its delay.
fn deliver_late(records: &[Record], max_delay_s: f64) -> Vec<Record> {
    let mut scans: Vec<(Time, RadarScan)> = Vec::new();
    let mut out = Vec::new();
    let mut n = 0u64;
    for r in records {
        match r {
            Record::Radar(s) => {
                // A deterministic spread of delays: 0, 0.1, ..., 1.0 of the maximum.
                let share = (n % 11) as f64 / 10.0;
                n += 1;
                let due = Time(s.t.0 + (share * max_delay_s * 1e9) as i64 - 1_000_000);
                scans.push((due, s.clone()));
            }
            Record::Imu(s) => {
                // Scans due before this sample arrive now, after every older sample, in
                // the order they fall due.
                scans.sort_by_key(|(due, _)| *due);
                while scans.first().is_some_and(|(due, _)| *due < s.t) {
                    out.push(Record::Radar(scans.remove(0).1));
                }
                out.push(r.clone());
            }
            // The estimator reads neither (the barometer stage is not part of it yet).
            Record::GroundTruth(_) | Record::Baro(_) => {}
        }
    }
    out.extend(scans.into_iter().map(|(_, s)| Record::Radar(s)));
    out
}

fn max_state_difference(a: &ImuState, b: &ImuState) -> (f64, f64) {
    ((a.p - b.p).norm().max((a.v - b.v).norm()), a.q.angle_to(&b.q))
}

#[test]
fn late_scans_give_the_in_order_estimate() {
    let sim = flight(4);
    let in_order = sensor_records(&sim);
    let late = deliver_late(&in_order, 0.1);
    let late_count = {
        // How many scans actually arrived after newer IMU samples.
        let mut newest = Time(i64::MIN);
        late.iter()
            .filter(|r| match r {
                Record::Imu(s) => {
                    newest = s.t;
                    false
                }
                Record::Radar(s) => s.t < newest,
                _ => false,
            })
            .count()
    };
    let scans = in_order.iter().filter(|r| matches!(r, Record::Radar(_))).count();
    assert!(late_count > scans * 3 / 4, "{late_count} of {scans} scans late");

    let a = drive(&sim, &in_order, delayed(0.1));
    let b = drive(&sim, &late, delayed(0.1));
    assert_eq!(a.reports.len(), b.reports.len());
    assert!(b.reports.iter().all(|r| r.warnings.iter().all(|w| !matches!(w, EstimatorWarning::LateScan { .. }))));
    assert_eq!(a.outputs.len(), b.outputs.len());
    for ((t, x), (_, y)) in a.outputs.iter().zip(&b.outputs) {
        let (dp, dq) = max_state_difference(x, y);
        assert!(dp < 1e-9 && dq < 1e-9, "at {t}: {dp} m or m/s, {dq} rad apart");
    }
    // After the flush the delayed filter is the undelayed one: the horizon changes when a
    // correction reaches the output, not the estimate.
    let c = drive(&sim, &in_order, delayed(0.0));
    let (dp, dq) = max_state_difference(&a.last, &c.last);
    assert!(dp < 1e-9 && dq < 1e-9, "final states {dp} m or m/s, {dq} rad apart");
}

#[test]
fn without_a_horizon_late_scans_are_fused_at_the_filter_time() {
    let sim = flight(4);
    let late = deliver_late(&sensor_records(&sim), 0.1);
    // No horizon at all: not even the 25 ms of the gyro's window around each scan.
    let mut config = delayed(0.0);
    config.scan_imu.rate_window_s = 0.0;
    let (mut est, first) = estimator(&sim, config);
    let mut warned = 0;
    for r in &late {
        match r {
            Record::Imu(s) if s.t > first.t => {
                warned += est.push_imu(*s).unwrap().iter().filter(|r| !r.warnings.is_empty()).count();
            }
            Record::Radar(scan) => est.push_scan(scan.clone()),
            _ => {}
        }
    }
    let scans = late.iter().filter(|r| matches!(r, Record::Radar(_))).count();
    assert!(est.too_late() > scans * 3 / 4, "{} of {scans} scans counted too late", est.too_late());
    assert!(warned > scans * 3 / 4, "{warned} late-scan warnings");
}

#[test]
fn the_output_is_the_filter_state_predicted_through_the_horizon() {
    let sim = flight(5);
    let records = sensor_records(&sim);
    let (mut est, first) = estimator(&sim, delayed(0.05));
    let (mut checked, mut compared) = (0, 0);
    for r in &records {
        match r {
            Record::Imu(s) if s.t > first.t => {
                est.push_imu(*s).unwrap();
                let lag = s.t.seconds_since(est.filter().time());
                assert!((0.0..=0.05 + 1e-9).contains(&lag), "filter {lag} s behind");
                // The output integrated afresh from the filter through the buffered samples
                // equals the incrementally kept one.
                let again = est.predict(s.t).unwrap();
                assert_eq!(again.t, s.t);
                let fresh = est.predict(Time(s.t.0 - 1)).unwrap();
                let (dp, dq) = max_state_difference(&fresh.state, &again.state);
                assert!(dp < 1e-3 && dq < 1e-3, "1 ns apart: {dp}, {dq}");
                if checked % 50 == 0 {
                    // The covariance at the output is the filter's propagated through the
                    // horizon: catching the filter up (when no scan falls in the horizon)
                    // gives the same matrix.
                    let cov = est.latest_covariance();
                    assert!((cov - cov.transpose()).norm() == 0.0, "symmetric");
                    assert!(cov.symmetric_eigenvalues().min() > -1e-12, "positive semi-definite");
                    let mut caught_up = est.clone();
                    if caught_up.flush().unwrap().is_empty() {
                        let direct = caught_up.filter_mut().imu_covariance();
                        let diff = (0..15)
                            .flat_map(|i| (0..15).map(move |j| (i, j)))
                            .map(|(i, j)| (cov[(i, j)] - direct[(i, j)]).abs())
                            .fold(0.0, f64::max);
                        assert!(diff < 1e-12 * cov.norm(), "propagated and caught-up covariances differ by {diff}");
                        compared += 1;
                    }
                }
                checked += 1;
            }
            Record::Radar(scan) => est.push_scan(scan.clone()),
            _ => {}
        }
    }
    assert!(checked > 2000);
    assert!(compared > 10, "{compared} covariance comparisons");
    assert!(est.predict(Time(est.filter().time().0 - 1)).is_err(), "no prediction before the filter's time");
}

#[test]
fn prediction_holds_the_last_reading() {
    // At rest and level: the accelerometer cancels gravity, so the prediction stays put.
    let t0 = Time::from_secs_f64(100.0);
    let rest = |t: Time| ImuSample { t, accel: Vector3::new(0.0, 0.0, 9.81), gyro: Vector3::zeros() };
    let init = init_from_state(t0, ImuState::default(), &InitSigmas::default());
    let mut est = OnlineEstimator::new(delayed(0.1), &init, rest(t0), &sensors::Extrinsics::default()).unwrap();
    for k in 1..=100 {
        est.push_imu(rest(Time(t0.0 + k * 5_000_000))).unwrap();
    }
    let ahead = est.predict(Time::from_secs_f64(101.5)).unwrap();
    assert!(ahead.state.p.norm() < 1e-9 && ahead.state.v.norm() < 1e-9, "{:?}", ahead.state);
    assert!(ahead.acceleration.norm() < 1e-9 && ahead.angular_velocity.norm() == 0.0);
    // Rotating at a constant rate: the prediction turns on with the held gyro reading.
    let spin = |t: Time| ImuSample { t, accel: Vector3::new(0.0, 0.0, 9.81), gyro: Vector3::new(0.0, 0.0, 0.5) };
    let t1 = Time::from_secs_f64(100.505);
    est.push_imu(spin(t1)).unwrap();
    let later = est.predict(Time(t1.0 + 200_000_000)).unwrap();
    let yaw_gain = later.state.q.euler_angles().2 - est.latest().state.q.euler_angles().2;
    assert!((yaw_gain - 0.1).abs() < 1e-9, "yaw gained {yaw_gain} rad in 0.2 s at 0.5 rad/s");
}

#[test]
fn a_zero_budget_runs_the_doppler_update_only() {
    let sim = flight(6);
    let records = sensor_records(&sim);
    let mut config = RioConfig::default();
    config.online.scan_budget_ms = Some(0.0);
    let zero = drive(&sim, &records, config);
    assert!(zero.reports.iter().all(|r| r.skipped("landmark") && r.skipped("trail")));
    assert!(zero.reports.iter().all(
        |r| r.updates("trail").accepted + r.updates("landmark").accepted == 0 && r.value("landmarks") == Some(0.0)
    ));
    let doppler: usize = zero.reports.iter().map(|r| r.updates("doppler").accepted).sum();
    assert!(doppler > 1000, "{doppler} Doppler rows");

    let mut config = RioConfig::default();
    config.online.scan_budget_ms = Some(1e6);
    let ample = drive(&sim, &records, config);
    let unlimited = drive(&sim, &records, RioConfig::default());
    assert!(ample.reports.iter().all(|r| !r.skipped("landmark") && !r.skipped("trail")));
    let (dp, dq) = max_state_difference(&ample.last, &unlimited.last);
    assert!(dp < 1e-12 && dq < 1e-12, "an ample budget changes nothing: {dp}, {dq}");
    let trails: usize = ample.reports.iter().map(|r| r.updates("trail").accepted).sum();
    assert!(trails > 100, "{trails} trail rows with an ample budget");
    // Doppler-only still tracks (drift within a few % over this short flight).
    let truth = sim.ground_truth.last().unwrap();
    let error = (zero.last.p - truth.position).norm();
    assert!(error < 0.05 * sim.stats.flight_length_m, "{error} m over {} m", sim.stats.flight_length_m);
}

#[test]
fn bad_online_settings_are_errors() {
    let sim = flight(1);
    for (delay, budget) in [(-0.1, None), (f64::NAN, None), (0.0, Some(-1.0)), (0.0, Some(f64::INFINITY))] {
        let mut c = RioConfig::default();
        c.online.max_scan_delay_s = delay;
        c.online.scan_budget_ms = budget;
        let first = sim.imu[0];
        let init = init_from_state(first.t, ImuState::default(), &InitSigmas::default());
        let e = OnlineEstimator::new(c, &init, first, &sim.extrinsics).err().expect("rejected");
        assert!(e.to_string().contains("online"), "{e}");
    }
}

/// With the radar time offset estimated the horizon holds half the acceleration window
/// (scan_imu.acceleration_window_s), so a stream fuses each scan with the same samples
/// around it as a run over the whole recording: the two end in the same state and offset.
#[test]
fn with_the_offset_estimated_a_stream_sees_the_window_a_recording_gives() {
    let mut cfg = SimConfig::scenario(Scenario::Random, 5);
    cfg.random_flight.flight_s = 12.0;
    cfg.radar.time_offset_s = 0.02;
    let sim = simulate(&cfg).unwrap();
    let records = sensor_records(&sim);
    let mut config = RioConfig::default();
    config.time_offset.estimate = true;

    let (mut stream, first) = estimator(&sim, config.clone());
    for r in &records {
        match r {
            Record::Imu(s) if s.t > first.t => drop(stream.push_imu(*s).unwrap()),
            Record::Radar(scan) if scan.t > first.t => stream.push_scan(scan.clone()),
            _ => {}
        }
    }
    stream.flush().unwrap();
    assert_eq!(stream.too_late(), 0);

    let init = init_from_state(
        first.t,
        ImuState { p: sim.ground_truth[0].position, q: sim.ground_truth[0].orientation, ..ImuState::default() },
        &InitSigmas::default(),
    );
    let mut recording = OnlineEstimator::over_recording(config, &init, first, &sim.extrinsics).unwrap();
    let imu: Vec<ImuSample> = sim.imu.iter().copied().filter(|s| s.t > first.t).collect();
    let mut scans = records
        .iter()
        .filter_map(|r| if let Record::Radar(s) = r { Some(s) } else { None })
        .filter(|s| s.t > first.t)
        .peekable();
    for (k, s) in imu.iter().enumerate() {
        // Each scan goes in well before the filter reaches its measurement time.
        while let Some(scan) = scans.next_if(|scan| scan.t.0 - 200_000_000 <= s.t.0) {
            recording.push_scan(scan.clone());
        }
        recording.push_imu_seeing(*s, &imu[k + 1..]).unwrap();
    }
    recording.flush().unwrap();

    let (a, b) = (stream.filter(), recording.filter());
    println!("offset: stream {:.3} ms, recording {:.3} ms", a.radar_time_offset() * 1e3, b.radar_time_offset() * 1e3);
    assert!((a.radar_time_offset() - b.radar_time_offset()).abs() < 1e-9);
    let (dp, dq) = max_state_difference(&a.imu_state(), &b.imu_state());
    assert!(dp < 1e-9 && dq < 1e-9, "{dp} m, {dq} rad");
}
