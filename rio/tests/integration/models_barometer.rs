//! The barometer stage's height model (rio::stages::barometer): its Jacobians over random
//! states, and its residual.

use crate::models_support::*;
use eskf::strategies::FilterSpec;
use eskf::{check_jacobians, MeasurementModel};
use proptest::prelude::*;
use rio::stages::barometer::BaroHeight;

#[test]
fn jacobians_over_random_states() {
    let strategy = (scenario(FilterSpec::default()), -50.0..50.0f64, -20.0..20.0f64, 0.05..2.0f64, 0.0..0.5f64);
    let worst = check_all(strategy, |(mut s, b, h, sigma, lag_s)| {
        let offset = s.filter.add_block("barometer offset", b, &[1.0]).unwrap();
        let model = BaroHeight { position: s.imu.position, velocity: s.imu.velocity, offset, height: h, lag_s, sigma };
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("barometer height: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn the_residual_is_the_height_left_unexplained() {
    let mut s = one_scenario(FilterSpec::default());
    let offset = s.filter.add_block("barometer offset", 2.5, &[1.0]).unwrap();
    let p_z = s.state().get(s.imu.position).unwrap().z;
    let v_z = s.state().get(s.imu.velocity).unwrap().z;
    // A window mean 0.1 s old: the height then was p_z − 0.1 v_z.
    let (position, velocity) = (s.imu.position, s.imu.velocity);
    let exact = BaroHeight { position, velocity, offset, height: p_z - 0.1 * v_z + 2.5, lag_s: 0.1, sigma: 0.3 };
    assert_eq!(exact.linearize(s.state()).unwrap().residual[0], 0.0);
    // One metre higher than predicted: +1.
    let higher = BaroHeight { height: exact.height + 1.0, ..exact.clone() };
    assert!((higher.linearize(s.state()).unwrap().residual[0] - 1.0).abs() < 1e-12);
    // A non-positive σ is an error, not a NaN.
    let bad = BaroHeight { sigma: 0.0, ..exact };
    assert!(bad.linearize(s.state()).is_err());
}
