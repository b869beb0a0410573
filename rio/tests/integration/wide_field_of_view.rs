//! A radar that sees wider than the preprocessing's angle gates (the defaults' are the TI
//! AWR1843's ±15° of elevation plus three σ): the simulated mission with a ±30° radar, at
//! twice the defaults' sensor noise, the estimator on its defaults. With the gate held at
//! ±25° it keeps, near the gate, only the detections whose elevation noise points inwards,
//! and the Doppler velocity's bias turns the extrinsics (seeds 1–3: 2.9°, 4.7° and 3.0°
//! off); the static scene beyond the gate moves it out (rio::doppler::field_of_view) to
//! 46.5–47.5°, and the extrinsics end 0.9°, 0.8° and 1.3° off (docs/rio.md, "A radar
//! wider than the gate").

use rio::RioConfig;
use rio_batch::run::{run, RunOutput, Start};
use rio_batch::EstimatorNoise;
use rio_sim::noise_scale::scale_sensor_noise;
use rio_sim::{simulate, SimConfig};

fn wide_radar_run(seed: u64, learn_field_of_view: bool) -> (RunOutput, f64) {
    let mut cfg = SimConfig { seed, ..SimConfig::default() };
    cfg.radar.fov_elevation_deg = 60.0;
    let sim = simulate(&scale_sensor_noise(&cfg, 2.0).unwrap()).unwrap();
    let mut defaults = RioConfig::default();
    defaults.preprocess.learn_field_of_view = learn_field_of_view;
    let config = EstimatorNoise::Defaults.apply(&sim.config, defaults);
    let out = run(&sim.records(), &config, &sim.extrinsics, Start::Rest { reference: None }).unwrap();
    let rotation_deg = (sim.extrinsics.rotation.inverse() * out.final_extrinsics.rotation).angle().to_degrees();
    (out, rotation_deg)
}

/// The elevation gate of the last scan, degrees.
fn last_elevation_gate(out: &RunOutput) -> f64 {
    let scan = out.scans.last().unwrap();
    scan.stages.iter().find_map(|s| s.value("elevation_gate_deg")).unwrap()
}

#[test]
fn a_radar_wider_than_the_gate_moves_it_and_keeps_its_calibration() {
    let (mut held, mut learnt) = (Vec::new(), Vec::new());
    for seed in 1..=3 {
        let (out_held, rot_held) = wide_radar_run(seed, false);
        let (out_learnt, rot_learnt) = wide_radar_run(seed, true);
        let gate = last_elevation_gate(&out_learnt);
        println!("seed {seed}: gate held {rot_held:.2}° off; moved to {gate:.1}°, {rot_learnt:.2}° off");
        assert_eq!(last_elevation_gate(&out_held), 25.0);
        assert!((35.0..60.0).contains(&gate), "seed {seed}: elevation gate {gate}°");
        held.push(rot_held);
        learnt.push(rot_learnt);
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(mean(&learnt) < 1.5, "extrinsics {:.2}° off on average with the gate moved", mean(&learnt));
    assert!(mean(&learnt) < 0.5 * mean(&held), "{:.2}° against {:.2}° with the gate held", mean(&learnt), mean(&held));
}

#[test]
fn a_radar_inside_the_gate_keeps_it() {
    // The mission's AWR1843 (±15°) at twice its noise: its noise tails beyond ±25° stay
    // under the 5 % of its static scene that would move the gate.
    let mut cfg = SimConfig { seed: 1, ..SimConfig::default() };
    cfg.radar.fov_elevation_deg = 30.0;
    let sim = simulate(&scale_sensor_noise(&cfg, 2.0).unwrap()).unwrap();
    let config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
    let out = run(&sim.records(), &config, &sim.extrinsics, Start::Rest { reference: None }).unwrap();
    let gate = |s: &rio::ScanReport| s.stages.iter().find_map(|st| st.value("elevation_gate_deg"));
    let moved = out.scans.iter().filter(|s| gate(s).is_some_and(|g| g != 25.0)).count();
    assert_eq!(moved, 0, "{moved} scans with the elevation gate moved");
}
