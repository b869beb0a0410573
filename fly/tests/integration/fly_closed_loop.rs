//! Closed-loop flights with the estimator as the only observer. The CI test flies the
//! take-off and the first seconds of the pattern; the ignored one is the acceptance run
//! of docs/fly.md (release: `cargo test --release --test fly_closed_loop -- --include-ignored`).

use rio_fly::{fly, mission_metrics, FaultConfig, FlyConfig, FlyConfigError, FlyError, Gains, Outcome, Phase};

#[test]
fn a_short_flight_with_the_estimator_and_faults_stays_stable() {
    // Rest 3 s, take-off, 9 s of the pattern; every fault on, 30 % of the scans dropped.
    let cfg = FlyConfig {
        seed: 4,
        faults: FaultConfig { drop_rate: 0.3, burst_rate_hz: 0.2, ..FaultConfig::default() },
        stop_after_s: Some(12.0),
        ..FlyConfig::default()
    };
    let f = fly(&cfg, &mut |_| {}).unwrap();
    assert_eq!(f.outcome, Outcome::Stopped);
    let m = mission_metrics(&f).unwrap();
    assert!(f.log.iter().any(|r| r.phase == Phase::Flying && r.true_p.z > 0.5), "it took off");
    // Bounded errors: the estimate follows the truth and the vehicle follows the setpoint
    // (measured at 53f6f01: up to 0.15 m and 0.14 m, controller RMSE 3.4 cm, tilt 3.9 deg).
    let worst_est = f.log.iter().filter_map(|r| r.estimate.map(|e| (e.state.p - r.true_p).norm())).fold(0.0, f64::max);
    assert!(worst_est < 0.25, "estimate off by up to {worst_est} m");
    assert!(m.tracking_true_max_m < 0.25, "true position off the setpoint by up to {} m", m.tracking_true_max_m);
    assert!(m.tracking_estimate_rmse_m < 0.06, "controller tracking RMSE {} m", m.tracking_estimate_rmse_m);
    assert!(m.max_tilt_deg < 10.0, "tilt up to {} deg", m.max_tilt_deg);
    // The faults happened and the estimator kept fusing scans.
    let s = &f.stats;
    assert!(s.scans_dropped_random > 0 && s.scans_fused > 60, "{s:?}");
    assert!(s.imu_interval_max_s > 0.0051 && s.imu_interval_min_s < 0.0049, "{s:?}");
    assert!(s.max_delivery_delay_s > 0.03, "{s:?}");
}

#[test]
fn bad_settings_are_errors() {
    let bad = FlyConfig { faults: FaultConfig { drop_rate: 1.5, ..FaultConfig::default() }, ..FlyConfig::default() };
    assert!(fly(&bad, &mut |_| {}).is_err());
    let bad = FlyConfig { init_after_s: 2.9, ..FlyConfig::default() };
    let err = fly(&bad, &mut |_| {}).err().expect("an error");
    assert!(
        matches!(
            &err,
            FlyError::Config(FlyConfigError::Mission(rio_sim::SimConfigError::OutOfRange {
                setting: "init_after_s",
                ..
            }))
        ),
        "{err}"
    );
    assert!(err.to_string().contains("init_after_s"), "{err}");
}

#[test]
#[ignore = "the acceptance run of docs/fly.md: three full missions (seconds in release)"]
fn three_missions_meet_the_accuracy_targets() {
    for seed in 1..=3 {
        let cfg = FlyConfig { seed, ..FlyConfig::default() };
        let f = fly(&cfg, &mut |_| {}).unwrap();
        let m = mission_metrics(&f).unwrap();
        println!("seed {seed}: {m:?}");
        assert_eq!(f.outcome, Outcome::Completed, "seed {seed}");
        assert!(m.scans_dropped_random as f64 > 0.07 * m.scans_generated as f64, "seed {seed}: drops");
        let drift = m.final_drift_percent.unwrap();
        assert!(drift < 1.5, "seed {seed}: final drift {drift} %");
        assert!(m.mae_norm_m < 0.3, "seed {seed}: MAE norm {} m", m.mae_norm_m);
    }
}

#[test]
fn an_unstable_controller_is_reported_as_a_crash() {
    // An attitude loop as fast as the rate loop inside it, against 30 ms motors: it diverges.
    let gains = Gains {
        attitude: [60.0, 60.0, 4.0],
        rate: [60.0, 60.0, 12.0],
        max_rate_rad_s: [30.0, 30.0, 1.5],
        ..Gains::default()
    };
    let cfg = FlyConfig { gains, stop_after_s: Some(12.0), ..FlyConfig::default() };
    let f = fly(&cfg, &mut |_| {}).unwrap();
    assert!(matches!(&f.outcome, Outcome::Crashed(why) if why.contains("tilted")), "{:?}", f.outcome);
    assert!(!f.outcome.is_success());
    assert!(!mission_metrics(&f).unwrap().completed);
}
