//! A calibration.toml far off (rio_batch::rerun): the first run learns the calibration but
//! settles partly wrong, and its data rule out where it started, so `rio run` runs the
//! recording again from what it learnt; a calibration the data agree with runs once.

use nalgebra::{UnitQuaternion, Vector3};
use rio::RioConfig;
use rio_batch::run::{run, RunOutput, Start};
use rio_batch::EstimatorNoise;
use rio_sim::{simulate, SimConfig};
use sensors::Extrinsics;

/// The calibration error of a run: translation (m) and rotation (degrees).
fn error(out: &RunOutput, truth: &Extrinsics) -> (f64, f64) {
    let t = (out.final_extrinsics.translation - truth.translation).norm();
    (t, out.final_extrinsics.rotation.angle_to(&truth.rotation).to_degrees())
}

#[test]
fn a_calibration_far_off_is_run_again_from_what_the_first_run_learnt() {
    let sim = simulate(&SimConfig { seed: 1, ..SimConfig::default() }).unwrap();
    let truth = sim.extrinsics;
    // 20 cm and 10 degrees per axis off: 7 and 6 times the default prior's σ (5 cm, 3°).
    let off = 10f64.to_radians();
    let start = Extrinsics {
        translation: truth.translation + Vector3::new(-0.2, -0.2, -0.2),
        rotation: UnitQuaternion::from_euler_angles(off, off, off) * truth.rotation,
    };
    let config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
    let begin = Start::Rest { reference: Some(sim.ground_truth[0]) };
    let records = sim.records();
    let out = run(&records, &config, &start, begin).unwrap();
    let mut once = config.clone();
    once.calibration.max_reruns = 0;
    let single = run(&records, &once, &start, begin).unwrap();
    let (first, last) = (out.passes.first().unwrap(), out.passes.last().unwrap());
    let ((t1, r1), (t, r)) = (error(&single, &truth), error(&out, &truth));
    println!(
        "{} runs; first moved {:.3} m {:.2} deg (χ² {:.1} in the prior), last {:.3} m {:.2} deg (χ² {:.1} in its σ); \
         calibration error {t1:.3} m {r1:.2} deg after one run, {t:.3} m {r:.2} deg after all",
        out.passes.len(),
        first.departure.translation_m,
        first.departure.rotation_deg,
        first.departure.in_prior,
        last.departure.translation_m,
        last.departure.rotation_deg,
        last.departure.in_final,
    );
    assert!(out.passes.len() >= 2, "{} runs", out.passes.len());
    assert_eq!(single.passes.len(), 1);
    assert_eq!(first.start, start);
    assert!(first.beyond_prior && single.passes[0].beyond_prior);
    // Each later run starts where the one before it ended.
    assert!(out.passes.windows(2).all(|w| w[1].start != w[0].start));
    // Seeds 1 to 6: 2.74, 3.05, 2.30, 3.12, 4.20, 3.11 degrees after one run; 0.59, 1.09,
    // 0.23, 0.88, 1.65, 1.14 after all (two runs each), 1.7 to 1.2 cm either way.
    assert!(r < 0.5 * r1 && r < 2.0, "rotation error {r:.2} deg after all runs, {r1:.2} after one");
    assert!(t < 0.03, "translation error {t:.3} m after all runs, {t1:.3} after one");
}

#[test]
fn the_true_calibration_runs_once() {
    let sim = simulate(&SimConfig { seed: 2, ..SimConfig::default() }).unwrap();
    let config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
    let begin = Start::Rest { reference: Some(sim.ground_truth[0]) };
    let out = run(&sim.records(), &config, &sim.extrinsics, begin).unwrap();
    let d = out.passes[0].departure;
    println!(
        "moved {:.3} m {:.2} deg (χ² {:.1} in the prior, {:.1} in its σ)",
        d.translation_m, d.rotation_deg, d.in_prior, d.in_final
    );
    assert_eq!(out.passes.len(), 1);
    assert!(!out.passes[0].beyond_prior && !out.passes[0].ruled_out);
}
