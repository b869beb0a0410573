//! The default mission and random flights: shape, start at rest, determinism,
//! consistent kinematics, and the noise-free IMU integrating back to the truth.

use nalgebra::Vector3;
use proptest::prelude::*;
use rio_sim::{simulate, Scenario, SimConfig};
use sensors::imu::{integrate, ImuState};
use sensors::Trajectory;

fn cases() -> u32 {
    if std::env::var("CI").is_ok() {
        16
    } else {
        128
    }
}

#[test]
fn mission_is_about_28_m_starts_at_rest_and_ends_hovering() {
    let cfg = SimConfig { noise_free: true, ..SimConfig::default() };
    let sim = simulate(&cfg).unwrap();
    let len = sim.stats.flight_length_m;
    assert!((27.0..29.5).contains(&len), "mission length {len} m");
    assert!((60.0..90.0).contains(&sim.stats.duration_s), "duration {} s", sim.stats.duration_s);
    // At least 3 s at the origin, level, reading gravity only.
    let rest: Vec<_> =
        sim.imu.iter().zip(&sim.ground_truth).take_while(|(s, _)| s.t.seconds_since(sim.start) <= 3.0).collect();
    assert!(rest.len() >= 600);
    for (s, p) in rest {
        assert!(p.position.norm() < 1e-12 && p.orientation.angle() < 1e-12);
        assert!((s.accel - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12 && s.gyro.norm() < 1e-12);
    }
    let end = sim.trajectory.kinematics(sim.stats.duration_s);
    assert!(end.v.norm() < 1e-12 && end.w.norm() < 1e-12, "hovering");
    assert!(end.p.z > 0.5, "still in the air");
    // IMU at 200 Hz and radar at 15 Hz over the whole recording.
    let imu_span = sim.imu.last().unwrap().t.seconds_since(sim.imu[0].t);
    assert!((sim.imu.len() as f64 - imu_span * 200.0 - 1.0).abs() < 1.5);
    assert!((sim.stats.scans_generated as f64 - sim.stats.duration_s * 15.0).abs() < 2.0);
    // Inside the room, with the radar seeing the floor.
    for p in &sim.ground_truth {
        assert!(
            (0..3).all(|i| p.position[i] > sim.world.room_min[i] + 0.5 && p.position[i] < sim.world.room_max[i] - 0.5)
        );
    }
}

#[test]
fn same_seed_same_data_other_seed_other_data() {
    let cfg = SimConfig::scenario(Scenario::Random, 21);
    let (a, b) = (simulate(&cfg).unwrap(), simulate(&cfg).unwrap());
    assert_eq!(a.records(), b.records());
    assert_eq!(a.scan_truth, b.scan_truth);
    let c = simulate(&SimConfig::scenario(Scenario::Random, 22)).unwrap();
    assert_ne!(a.ground_truth, c.ground_truth);
    let m1 = simulate(&SimConfig { seed: 3, ..SimConfig::default() }).unwrap();
    let m2 = simulate(&SimConfig { seed: 4, ..SimConfig::default() }).unwrap();
    assert_eq!(m1.ground_truth, m2.ground_truth, "the mission's path does not depend on the seed");
    assert_ne!(m1.imu, m2.imu, "its noise does");
}

#[test]
fn epoch_start_time_stamps_everything() {
    let cfg = SimConfig { start_time_s: 1_700_000_000.0, ..SimConfig::scenario(Scenario::Random, 2) };
    let sim = simulate(&cfg).unwrap();
    assert_eq!(sim.imu[0].t, sensors::Time(1_700_000_000_000_000_000));
    assert_eq!(sim.ground_truth[0].t, sim.imu[0].t);
    assert!(sim.scans[0].t >= sim.imu[0].t);
    let base = simulate(&SimConfig::scenario(Scenario::Random, 2)).unwrap();
    assert_eq!(base.imu[100].accel, sim.imu[100].accel, "the epoch only shifts time stamps");
}

#[test]
fn noise_free_imu_integrates_back_to_the_trajectory_over_10_s() {
    let cfg = SimConfig { noise_free: true, ..SimConfig::default() };
    let sim = simulate(&cfg).unwrap();
    // From 3 s (take-off) to 13 s: the flight's most dynamic start.
    let i0 = sim.imu.iter().position(|s| s.t.seconds_since(sim.start) >= 3.0).unwrap();
    let i1 = i0 + 2000;
    let gt = &sim.ground_truth[i0];
    let mut state = ImuState {
        p: gt.position,
        q: gt.orientation,
        v: sim.imu_truth[i0].velocity,
        b_a: Vector3::zeros(),
        b_g: Vector3::zeros(),
    };
    for i in i0..i1 {
        state = integrate(&state, &sim.imu[i], &sim.imu[i + 1]);
    }
    let truth = &sim.ground_truth[i1];
    let dp = (state.p - truth.position).norm();
    let dq = (truth.orientation.inverse() * state.q).angle();
    let dv = (state.v - sim.imu_truth[i1].velocity).norm();
    assert!(dp < 0.01 && dq < 1e-4 && dv < 2e-3, "after 10 s: {dp} m, {dq} rad, {dv} m/s");
}

#[test]
fn noisy_imu_has_the_configured_biases_and_noise() {
    let sim = simulate(&SimConfig::default()).unwrap();
    let ideal = simulate(&SimConfig { noise_free: true, ..SimConfig::default() }).unwrap();
    let n = sim.imu.len() as f64;
    let mut sq = 0.0;
    for ((s, i), t) in sim.imu.iter().zip(&ideal.imu).zip(&sim.imu_truth) {
        sq += (s.gyro - i.gyro - t.gyro_bias).norm_squared();
    }
    let sigma = (sq / (3.0 * n)).sqrt();
    let expect = sim.config.imu.noise.gyro_sample_sigma(200.0);
    assert!((sigma / expect - 1.0).abs() < 0.05, "gyro white noise {sigma} vs {expect}");
    assert!(sim.imu_truth[0].accel_bias.norm() > 0.0 && ideal.imu_truth[0].accel_bias.norm() == 0.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Random flights start at rest at the origin and their derivatives agree with
    /// the pose: velocity with the position's derivative, rate with the rotation's.
    #[test]
    fn random_flights_are_smooth_and_consistent(seed in 0u64..1_000_000, probe in 0.0..1.0f64) {
        let mut cfg = SimConfig::scenario(Scenario::Random, seed);
        cfg.random_flight.flight_s = 20.0;
        let flight = cfg.random_flight.flight(seed).unwrap();
        let traj = &flight.trajectory;
        let k0 = traj.kinematics(0.0);
        prop_assert!(k0.p.norm() == 0.0 && k0.q.angle() < 1e-15 && k0.v.norm() == 0.0);
        prop_assert!(traj.kinematics(2.999).v.norm() < 1e-12, "at rest for 3 s");
        prop_assert!(traj.max_acceleration() < 1.5);
        let t = 3.0 + probe * (flight.duration_s - 3.0);
        let h = 1e-5;
        let (a, k, b) = (traj.kinematics(t - h), traj.kinematics(t), traj.kinematics(t + h));
        prop_assert!(((b.p - a.p) / (2.0 * h) - k.v).norm() < 1e-6);
        let w_num = (a.q.inverse() * b.q).scaled_axis() / (2.0 * h);
        prop_assert!((w_num - k.w).norm() < 1e-6, "rate {} vs {}", w_num, k.w);
        prop_assert!(k.w.norm() < 1.5, "body rate {}", k.w.norm());
    }
}

/// The figures quoted in docs/simulator.md (run with `--release -- --nocapture`).
#[test]
fn default_mission_figures_and_time() {
    let start = std::time::Instant::now();
    let sim = simulate(&SimConfig::default()).unwrap();
    let elapsed = start.elapsed();
    let s = &sim.stats;
    println!(
        "default mission: {:.1} s, {:.2} m, {} scatterers, {} scans, points per scan min/median/max {}/{}/{}, clutter {:.1} %, simulated in {:.0} ms",
        s.duration_s,
        s.flight_length_m,
        s.scatterers,
        s.scans_generated,
        s.points_per_scan_min,
        s.points_per_scan_median,
        s.points_per_scan_max,
        100.0 * s.clutter_share(),
        elapsed.as_secs_f64() * 1e3
    );
    assert!(elapsed.as_secs_f64() < 5.0, "simulating the mission took {elapsed:?}");
    let dir = std::env::temp_dir().join(format!("rio-sim-figures-{}", std::process::id()));
    let start = std::time::Instant::now();
    sim.write_dataset(&dir).unwrap();
    println!("written as a dataset in {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
    let _ = std::fs::remove_dir_all(&dir);
    assert!((0.12..0.18).contains(&s.clutter_share()));
    assert!(s.points_per_scan_median >= 15 && s.points_per_scan_max <= 100);
}
