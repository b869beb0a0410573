//! An event the IMU model does not know (here a phantom 0.5 m/s velocity step in the IMU
//! readings, as a collision or a touch-down the IMU misrepresents would give) leaves the
//! filter sure of a wrong velocity; the Doppler gate would then reject every later scan.
//! `[updates] doppler_reset_after_scans` widens the velocity covariance after that many rejected
//! scans in a row, and the estimate recovers.

use rio::{EstimatorWarning, RioConfig};
use rio_batch::run::{position_errors, run, Start};
use rio_batch::EstimatorNoise;
use rio_sim::{simulate, SimConfig};
use sensors::Record;

/// The largest position error after the event, m, and the scans' warnings.
fn after_a_phantom_step(reset_after: usize) -> (f64, Vec<EstimatorWarning>) {
    let sim = simulate(&SimConfig::default()).expect("valid simulation");
    let t_event = sim.imu[0].t.0 + 20_000_000_000;
    let mut records = sim.records();
    // One 5 ms IMU sample reads 100 m/s² more along x: 0.5 m/s that never happened.
    let sample = records
        .iter_mut()
        .find_map(|r| match r {
            Record::Imu(s) if s.t.0 >= t_event => Some(s),
            _ => None,
        })
        .expect("an IMU sample after 20 s");
    sample.accel.x += 100.0;
    let mut config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
    config.updates.doppler_reset_after_scans = reset_after;
    let out = run(&records, &config, &sim.extrinsics, Start::Rest { reference: sim.ground_truth.first().copied() })
        .expect("the run succeeds");
    let worst = position_errors(&out.estimates, &sim.ground_truth)
        .iter()
        .filter(|(t, _)| t.0 > t_event)
        .map(|(_, e)| e.norm())
        .fold(0.0, f64::max);
    (worst, out.scans.iter().flat_map(|s| s.warnings.clone()).collect())
}

#[test]
fn a_velocity_the_imu_model_missed_is_recovered_after_rejected_doppler_scans() {
    let (with_reset, warnings) = after_a_phantom_step(5);
    let (without, _) = after_a_phantom_step(0);
    // On the defaults, as a user runs it: 0.20 m with the reset, 0.85 m without (at 2973302;
    // told the simulator's noise the filter is surer of its velocity: 0.18 m and 8.5 m).
    println!("largest error after the step: {with_reset:.3} m with the reset, {without:.3} m without");
    assert!(warnings.iter().any(|w| matches!(w, EstimatorWarning::VelocityReset { .. })), "{warnings:?}");
    assert!(warnings.iter().any(|w| w.to_string().contains("velocity covariance widened")), "{warnings:?}");
    assert!(with_reset < 0.5, "with the reset: {with_reset} m");
    assert!(without > 2.0 * with_reset, "the reset matters: {without} m without it, {with_reset} m with");
}
