//! Online calibration (paper V-C, figs. 7 and 8): starting 40 cm and 20 degrees per
//! axis off, the extrinsics converge on the simulated mission. The acceptance run is the
//! estimator on its defaults, as a user runs it; told the simulator's noise it is the
//! consistency reference.

use nalgebra::{UnitQuaternion, Vector3};
use rio::RioConfig;
use rio_batch::run::{run, Start};
use rio_batch::EstimatorNoise;
use rio_sim::{simulate, SimConfig};
use sensors::Extrinsics;

/// The targets: 3 cm and 1.5 degrees (the paper: 6.4 cm and 3.3 degrees on real data).
const MAX_TRANSLATION_M: f64 = 0.03;
const MAX_ROTATION_DEG: f64 = 1.5;

/// Seeds 1 to 3 of the mission, started 40 cm and 20 degrees per axis off with the prior
/// loosened to match; `noise` is the estimator's noise model.
fn converges_from_40_cm_and_20_degrees_off(noise: EstimatorNoise) {
    for seed in 1..=3 {
        let sim = simulate(&SimConfig { seed, ..SimConfig::default() }).unwrap();
        let truth = sim.extrinsics;
        let off = 20f64.to_radians();
        let start = Extrinsics {
            translation: truth.translation + Vector3::new(-0.4, -0.4, -0.4),
            rotation: UnitQuaternion::from_euler_angles(off, off, off) * truth.rotation,
        };
        let mut config = noise.apply(&sim.config, RioConfig::default());
        config.calibration.translation_sigma_m = 0.4;
        config.calibration.rotation_sigma_deg = 20.0;
        let begin = Start::Rest { reference: Some(sim.ground_truth[0]) };
        let out = run(&sim.records(), &config, &start, begin).unwrap();
        // A prior loosened to cover the offset is not wrong: the run is not repeated.
        assert_eq!(out.passes.len(), 1, "{noise}, seed {seed}: ran {} times", out.passes.len());
        let t_err = out.final_extrinsics.translation - truth.translation;
        let r_err = out.final_extrinsics.rotation.angle_to(&truth.rotation).to_degrees();
        println!(
            "{noise}, seed {seed}: calibration error {:.3} m ({:.3}, {:.3}, {:.3}), {:.2} deg",
            t_err.norm(),
            t_err.x,
            t_err.y,
            t_err.z,
            r_err
        );
        assert!(t_err.norm() < MAX_TRANSLATION_M, "{noise}, seed {seed}: translation error {t_err}");
        assert!(r_err < MAX_ROTATION_DEG, "{noise}, seed {seed}: rotation error {r_err} deg");
    }
}

#[test]
fn extrinsics_converge_from_40_cm_and_20_degrees_off_on_the_defaults() {
    // As `rio run` does for the built-in flight: RioConfig::default(), told the radar's
    // Doppler limit. Seeds 1, 2, 3: 1.8, 2.0, 1.8 cm and 0.51, 1.06, 0.55 degrees. Seed 2
    // ended 4.50 degrees off while its take-off turned the calibration about the vertical
    // (docs/rio-models.md, "Calibration axes the motion does not excite").
    converges_from_40_cm_and_20_degrees_off(EstimatorNoise::Defaults);
}

#[test]
fn extrinsics_converge_when_the_estimator_is_told_the_simulators_noise() {
    // The consistency reference (`--matched-noise`). Seeds 1, 2, 3: 1.6, 2.4, 1.9 cm and
    // 0.35, 0.34, 0.66 degrees.
    converges_from_40_cm_and_20_degrees_off(EstimatorNoise::Matched);
}
