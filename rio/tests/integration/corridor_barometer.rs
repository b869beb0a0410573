//! The barometer where the radar holds the height poorly: the corridor scene
//! (examples/scenarios/corridor.toml: side walls only, a bare floor and no ceiling
//! returns), with the simulator's barometer (offset, drift, white noise and gusts). Run as
//! a user runs it, on the defaults from rest without ground truth, the height error's RMS
//! with the barometer stage is at most half of that without it, on two seeds.

use rio::{Ablation, RioConfig};
use rio_batch::run::{position_errors, run, Start};
use rio_sim::{simulate, SimConfig};

/// RMS of the height error of a run on `sim` with `config`, m.
fn height_rms(sim: &rio_sim::Simulation, config: &RioConfig) -> f64 {
    let reference = Some(sim.ground_truth[0]);
    let out = run(&sim.records(), config, &sim.extrinsics, Start::Rest { reference }).unwrap();
    let errors = position_errors(&out.estimates, &sim.ground_truth);
    (errors.iter().map(|(_, e)| e.z * e.z).sum::<f64>() / errors.len() as f64).sqrt()
}

#[test]
fn the_barometer_at_least_halves_the_height_error_in_a_corridor() {
    let scene = SimConfig::from_toml_str(include_str!("../../../examples/scenarios/corridor.toml")).unwrap();
    for seed in [1, 2] {
        let sim = simulate(&SimConfig { seed, ..scene.clone() }).unwrap();
        assert!(!sim.baro.is_empty(), "the corridor scene simulates a barometer");
        let mut config = RioConfig::default();
        config.doppler_unwrap.unambiguous_velocity_m_s = Some(sim.config.radar.max_unambiguous_velocity_m_s);
        let with = height_rms(&sim, &config);
        let without = height_rms(&sim, &config.clone().ablation(Ablation::NoBarometer));
        eprintln!("seed {seed}: height RMS {with:.3} m with the barometer, {without:.3} m without");
        assert!(with <= 0.5 * without, "seed {seed}: {with:.3} m with, {without:.3} m without");
    }
}
