//! The estimator's cost per IMU step and per radar scan at the paper's settings
//! (7 clones, up to 25 landmarks, calibration estimated), on the state reached after
//! the first 20 s of the simulated mission (docs/performance.md, "Estimator (rio)").
//!
//! cargo bench --bench estimator
//!
//! Every case clones the prepared estimator outside the timed region
//! (`iter_batched_ref`), so each measurement starts from the same state.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rio::{RioConfig, RioEstimator};
use rio_sim::{simulate, SimConfig, Simulation};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::{ImuSample, RadarPoint, RadarScan, Record};
use std::hint::black_box;
use std::time::Duration;

/// Where the prepared states are taken.
const WARM_UP_S: f64 = 20.0;

/// An estimator with no pending scan, and the following IMU samples up to (not
/// including) the next scan's; plus the estimator just before that scan, the scan,
/// and the IMU sample that makes the estimator process it.
struct Prepared {
    idle: RioEstimator,
    next_samples: Vec<ImuSample>,
    before_scan: RioEstimator,
    scan: RadarScan,
    scan_sample: ImuSample,
}

fn prepare(sim: &Simulation, config: &RioConfig) -> Prepared {
    let records = sim.records();
    let first = sim.imu[0];
    let pose = sim.ground_truth[0];
    let state = ImuState { p: pose.position, q: pose.orientation, ..ImuState::default() };
    let init = init_from_state(first.t, state, &InitSigmas::default());
    let mut est = RioEstimator::new(config.clone(), &init, first, &sim.extrinsics).unwrap();
    let mut i = 0;
    // Run to the first scan after the warm-up, and process it with its IMU sample.
    loop {
        match &records[i] {
            Record::Imu(s) if s.t > first.t => {
                est.push_imu(*s).unwrap();
            }
            Record::Radar(s) if s.t.seconds_since(sim.start) >= WARM_UP_S => break,
            Record::Radar(s) => est.push_scan(s.clone()),
            _ => {}
        }
        i += 1;
    }
    let before_scan = est.clone();
    let Record::Radar(scan) = records[i].clone() else { unreachable!() };
    est.push_scan(scan.clone());
    i += 1;
    let scan_sample = loop {
        if let Record::Imu(s) = records[i] {
            break s;
        }
        i += 1;
    };
    assert_eq!(est.push_imu(scan_sample).unwrap().len(), 1);
    i += 1;
    let next_samples: Vec<ImuSample> = records[i..]
        .iter()
        .map_while(|r| match r {
            Record::Imu(s) => Some(Some(*s)),
            Record::GroundTruth(_) | Record::Baro(_) => Some(None),
            Record::Radar(_) => None,
        })
        .flatten()
        .collect();
    Prepared { idle: est, next_samples, before_scan, scan, scan_sample }
}

/// Each point of `scan` `copies` times, the copies offset by 2 cm steps along the line of
/// sight and 0.01 m/s in Doppler (distinct detections of one scatterer's neighbourhood).
fn duplicated(scan: &RadarScan, copies: usize) -> RadarScan {
    let mut points = Vec::with_capacity(scan.points.len() * copies);
    for p in &scan.points {
        for c in 0..copies {
            let k = c as f64;
            let u = p.position.normalize();
            points.push(RadarPoint { position: p.position + u * (0.02 * k), doppler: p.doppler + 0.01 * k, ..*p });
        }
    }
    RadarScan { t: scan.t, points }
}

/// The mission in a denser room (3x the surface and box densities) with a radar that
/// reports up to 200 points.
fn dense_config() -> SimConfig {
    let mut cfg = SimConfig::default();
    cfg.world.floor_density_per_m2 *= 3.0;
    cfg.world.wall_density_per_m2 *= 3.0;
    cfg.world.box_density_per_m2 *= 3.0;
    cfg.radar.max_points = 200;
    cfg
}

fn describe(name: &str, est: &mut RioEstimator, scan: Option<&RadarScan>) {
    let n = est.filter().state().dim();
    let points = scan.map_or(String::new(), |s| format!(", scan of {} points", s.points.len()));
    eprintln!(
        "{name}: state dim {n}, {} landmarks{points}",
        est.scan_stage::<rio::stages::LandmarkStage>().map_or(0, |s| s.pool().len())
    );
}

fn bench_estimator(c: &mut Criterion) {
    let sim = simulate(&SimConfig::default()).unwrap();
    let p = prepare(&sim, &RioConfig::default());
    let dense_sim = simulate(&dense_config()).unwrap();
    let dense = prepare(&dense_sim, &RioConfig::default());
    // With the defaults the simulated mission holds only 0-4 landmarks (few trails last
    // the 7 scans a promotion needs); to measure at the paper's ~25, promote after 3
    // scans and retire after 60 unseen ones.
    let mut full_pool = RioConfig::default();
    full_pool.trails.promote_after = 3;
    full_pool.landmarks.max_unseen_scans = Some(60);
    let full = prepare(&sim, &full_pool);
    for (name, prepared) in [("mission", &p), ("mission, full pool", &full), ("dense mission", &dense)] {
        let mut e = prepared.before_scan.clone();
        describe(name, &mut e, Some(&prepared.scan));
    }
    eprintln!(
        "dense mission: points per scan min {} median {} max {}",
        dense_sim.stats.points_per_scan_min,
        dense_sim.stats.points_per_scan_median,
        dense_sim.stats.points_per_scan_max
    );

    let mut g = c.benchmark_group("estimator");
    g.sample_size(30).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_millis(1500));

    // (a) One IMU step without a pending scan, and the steps between two scans (the
    // deferred cross terms accumulate over them; per step = this / their number).
    for (name, prepared) in [("", &p), ("_full_pool", &full)] {
        let sample = prepared.next_samples[0];
        g.bench_function(format!("imu_step{name}"), |b| {
            b.iter_batched_ref(
                || prepared.idle.clone(),
                |e| black_box(e.push_imu(black_box(sample)).unwrap()),
                BatchSize::SmallInput,
            )
        });
        let steps = prepared.next_samples.clone();
        g.bench_function(format!("imu_steps_between_scans_x{}{name}", steps.len()), |b| {
            b.iter_batched_ref(
                || prepared.idle.clone(),
                |e| {
                    for s in &steps {
                        black_box(e.push_imu(*s).unwrap());
                    }
                },
                BatchSize::SmallInput,
            )
        });
    }

    // (b) One radar scan: the push_imu that propagates to the scan, processes it and
    // propagates on to the sample.
    let scan_cases = [
        ("scan_mission", &p, p.scan.clone()),
        ("scan_mission_points_x2", &p, duplicated(&p.scan, 2)),
        ("scan_mission_points_x4", &p, duplicated(&p.scan, 4)),
        ("scan_mission_full_pool", &full, full.scan.clone()),
        ("scan_mission_full_pool_points_x4", &full, duplicated(&full.scan, 4)),
        ("scan_dense_world", &dense, dense.scan.clone()),
    ];
    for (name, prepared, scan) in scan_cases {
        eprintln!("{name}: {} points", scan.points.len());
        let sample = prepared.scan_sample;
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || {
                    let mut e = prepared.before_scan.clone();
                    e.push_scan(scan.clone());
                    e
                },
                |e| black_box(e.push_imu(black_box(sample)).unwrap()),
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();

    // Where a scan's time goes is in docs/performance.md; the spread over the whole
    // mission (the estimator's own per-scan wall time) is printed here.
    for (name, s) in [("mission", &sim), ("dense mission", &dense_sim)] {
        let out = rio_batch::run::run(
            &s.records(),
            &RioConfig::default(),
            &s.extrinsics,
            rio_batch::run::Start::Pose(s.ground_truth[0]),
        )
        .unwrap();
        let mut t: Vec<f64> = out.scans.iter().map(|r| r.processing_s * 1e6).collect();
        t.sort_by(f64::total_cmp);
        let pts: usize = out.scans.iter().map(|r| r.points_in).sum::<usize>() / out.scans.len().max(1);
        eprintln!(
            "{name}, whole run: {} scans, mean {pts} points, processing per scan median {:.0} us, p90 {:.0} us, max {:.0} us",
            t.len(),
            t[t.len() / 2],
            t[t.len() * 9 / 10],
            t[t.len() - 1]
        );
    }
}

criterion_group!(benches, bench_estimator);
criterion_main!(benches);
