//! The radar time offset as a filter block (docs/rio-models.md, "Radar time offset"),
//! against simulated radar stamps that lag their measurements (`[radar] time_offset_s`).
//!
//! - Exact data (noise-free sensors) on a random flight, every stage on and the
//!   calibration estimated: a 30 ms offset is recovered to within 2 ms and a zero offset
//!   to within 0.5 ms. The Doppler model carries `δt` through its own Jacobian, the
//!   distance models through the scan's clone, taken at `t + δt`.
//! - Noisy data on the defaults: estimating the offset costs nothing when there is none,
//!   and does not make a 30 ms offset worse than leaving it alone.
//! - A livelier flight (0.55 m/s² RMS acceleration): a 30 ms offset is estimated within
//!   2 ms, and the drift is no worse than with exact stamps.
//! - A consumer-grade IMU (the defaults' 0.03 m/s²/√Hz): the offset is within three of
//!   its own σ. The Doppler model's `δt` Jacobian is the radar's acceleration, averaged
//!   over a window centred on the scan (`scan_imu.acceleration_window_s`); from the one
//!   sample at the scan, whose noise is three times the flight's acceleration, the same
//!   runs ended 29 and 5 ms off with a σ of 0.9 ms.

use rio::RioConfig;
use rio_batch::run::{run, RunOutput, Start};
use rio_batch::EstimatorNoise;
use rio_eval::{evaluate, EvalOptions};
use rio_sim::{simulate, Scenario, SimConfig};
use sensors::StampedPose;

const OFFSET_S: f64 = 0.030;

fn flight(seed: u64, offset_s: f64, noise_free: bool, scenario: Scenario) -> (rio_sim::Simulation, RioConfig) {
    let mut cfg = SimConfig { seed, scenario, noise_free, ..SimConfig::default() };
    cfg.radar.time_offset_s = offset_s;
    let sim = simulate(&cfg).unwrap();
    let config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
    (sim, config)
}

fn estimated_offset(out: &RunOutput) -> f64 {
    out.scans.last().expect("scans were fused").time_offset_s
}

fn run_from_rest(sim: &rio_sim::Simulation, config: &RioConfig) -> RunOutput {
    let start = Start::Rest { reference: Some(sim.ground_truth[0]) };
    run(&sim.records(), config, &sim.extrinsics, start).unwrap()
}

fn final_drift_percent(out: &RunOutput, truth: &[StampedPose]) -> f64 {
    let poses: Vec<StampedPose> =
        out.estimates.iter().map(|e| StampedPose { t: e.t, position: e.state.p, orientation: e.state.q }).collect();
    evaluate(&poses, truth, &EvalOptions::default()).unwrap().final_drift_percent.expect("the flight has a length")
}

#[test]
fn exact_data_give_the_offset_to_2_ms() {
    for (offset, tolerance) in [(OFFSET_S, 0.002), (0.0, 0.0005)] {
        let (sim, mut config) = flight(1, offset, true, Scenario::Random);
        config.time_offset.estimate = true;
        let estimated = estimated_offset(&run_from_rest(&sim, &config));
        println!("noise-free random flight, true offset {:.1} ms: estimated {:.2} ms", offset * 1e3, estimated * 1e3);
        assert!((estimated - offset).abs() < tolerance, "estimated {estimated} s for {offset} s");
    }
}

#[test]
fn estimating_the_offset_does_not_cost_drift() {
    for seed in 1..=2 {
        let mut drift = Vec::new();
        for (offset, estimate) in [(0.0, false), (0.0, true), (OFFSET_S, false), (OFFSET_S, true)] {
            let (sim, mut config) = flight(seed, offset, false, Scenario::Mission);
            config.time_offset.estimate = estimate;
            let out = run_from_rest(&sim, &config);
            drift.push(final_drift_percent(&out, &sim.ground_truth));
            println!(
                "mission seed {seed}, offset {:.0} ms, estimated: {estimate}: final drift {:.3} %, offset {:.1} ms",
                offset * 1e3,
                drift.last().unwrap(),
                estimated_offset(&out) * 1e3
            );
        }
        // Within 0.1 percentage points: the runs differ in every association after the
        // first scans, which moves the drift of a 28 m flight by a few centimetres.
        assert!(drift[1] <= drift[0] + 0.1, "seed {seed}: estimating with no offset: {drift:?}");
        assert!(drift[3] <= drift[2] + 0.1, "seed {seed}: estimating a 30 ms offset: {drift:?}");
    }
}

#[test]
fn a_consumer_imu_leaves_the_offset_within_its_sigma() {
    for (seed, offset) in [(1, OFFSET_S), (2, 0.0)] {
        let mut cfg = SimConfig { seed, scenario: Scenario::Random, ..SimConfig::default() };
        cfg.radar.time_offset_s = offset;
        // The simulated IMU is as noisy as the estimator's defaults assume.
        cfg.imu.noise = RioConfig::default().imu;
        let sim = simulate(&cfg).unwrap();
        let mut config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
        config.time_offset.estimate = true;
        let out = run_from_rest(&sim, &config);
        let (estimated, sigma) = (estimated_offset(&out), out.scans.last().unwrap().time_offset_sigma_s);
        println!(
            "random flight seed {seed}, IMU 0.03 m/s²/√Hz, true offset {:.0} ms: estimated {:.1} ± {:.1} ms",
            offset * 1e3,
            estimated * 1e3,
            sigma * 1e3
        );
        assert!((estimated - offset).abs() < 3.0 * sigma, "seed {seed}: {estimated} ± {sigma} s for {offset} s");
    }
}

/// A livelier random flight (0.55 m/s² RMS acceleration, about 190 s) holds the
/// information the gentle mission lacks: on the defaults, seeds 1–4 with their stamps
/// 30 ms late end 28.3, 30.4, 29.9 and 30.6 ms (σ 1.2 ms), and their final drift (mean
/// 0.117 %) is no worse than with exact stamps and no offset estimated (0.128 %).
#[test]
fn a_lively_flight_gives_the_offset_within_2_ms_at_no_cost_in_drift() {
    let (mut exact, mut late) = (Vec::new(), Vec::new());
    for seed in 1..=4 {
        for offset in [0.0, OFFSET_S] {
            let mut cfg = SimConfig { seed, scenario: Scenario::Random, ..SimConfig::default() };
            cfg.radar.time_offset_s = offset;
            cfg.random_flight.cruise_speed_m_s = 1.2;
            cfg.random_flight.turn_sigma_deg = 25.0;
            cfg.random_flight.climb_sigma_m = 0.1;
            cfg.random_flight.yaw_sigma_deg = 10.0;
            let sim = simulate(&cfg).unwrap();
            let mut config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
            config.time_offset.estimate = offset > 0.0;
            let out = run(&sim.records(), &config, &sim.extrinsics, Start::Rest { reference: None }).unwrap();
            let drift = final_drift_percent(&out, &sim.ground_truth);
            let estimated = estimated_offset(&out);
            println!(
                "lively flight seed {seed}, {:.0} ms late: {:.2} ms, drift {drift:.3} %",
                offset * 1e3,
                estimated * 1e3
            );
            if offset > 0.0 {
                assert!((estimated - offset).abs() < 0.002, "seed {seed}: {estimated} s for {offset} s");
                late.push(drift);
            } else {
                exact.push(drift);
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(mean(&late) <= mean(&exact) + 0.02, "drift {late:?} late against {exact:?} exact");
}
