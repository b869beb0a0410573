//! The zero-velocity stage's model (rio::stages::zero_velocity): its Jacobians over random
//! states, and its residual.

use crate::models_support::*;
use eskf::strategies::FilterSpec;
use eskf::{check_jacobians, MeasurementModel};
use proptest::prelude::*;
use rio::stages::zero_velocity::ZeroVelocity;

#[test]
fn jacobians_over_random_states() {
    let strategy = (scenario(FilterSpec::default()), 0.001..1.0f64);
    let worst = check_all(strategy, |(s, sigma)| {
        let model = ZeroVelocity::new(s.imu.velocity, sigma).unwrap();
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("zero velocity: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn the_residual_is_the_negated_velocity() {
    let s = one_scenario(FilterSpec::default());
    let v = *s.state().get(s.imu.velocity).unwrap();
    let lin = ZeroVelocity::new(s.imu.velocity, 0.025).unwrap().linearize(s.state()).unwrap();
    assert_eq!(lin.residual.as_slice(), (-v).as_slice());
    assert!(ZeroVelocity::new(s.imu.velocity, 0.0).is_err());
    assert!(ZeroVelocity::new(s.imu.velocity, f64::NAN).is_err());
}
