//! The zero-velocity stage's model (rio::stages::zero_velocity): its Jacobians over random
//! states, and its residual.

use crate::models_support::*;
use eskf::strategies::FilterSpec;
use eskf::{check_jacobians, MeasurementModel};
use nalgebra::Vector3;
use proptest::prelude::*;
use rio::stages::zero_velocity::{ZeroAngularRate, ZeroVelocity};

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

#[test]
fn angular_rate_jacobians_over_random_states() {
    let strategy = (scenario(FilterSpec::default()), -0.01..0.01f64, 1e-5..1e-2f64);
    let worst = check_all(strategy, |(s, w, sigma)| {
        let model =
            ZeroAngularRate::new(s.imu.gyro_bias, Vector3::new(w, -w, 0.5 * w), Vector3::repeat(sigma)).unwrap();
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("zero angular rate: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn the_angular_rate_residual_is_the_mean_reading_less_the_bias() {
    let s = one_scenario(FilterSpec::default());
    let b = *s.state().get(s.imu.gyro_bias).unwrap();
    let mean = Vector3::new(0.003, -0.002, 0.001);
    let model = ZeroAngularRate::new(s.imu.gyro_bias, mean, Vector3::zeros()).unwrap();
    let lin = model.linearize(s.state()).unwrap();
    assert_eq!(lin.residual.as_slice(), (mean - b).as_slice());
    // An exact reading still has a variance (the floor), a broken one is an error.
    assert!(model.sigma.iter().all(|s| *s > 0.0));
    assert!(ZeroAngularRate::new(s.imu.gyro_bias, Vector3::repeat(f64::NAN), Vector3::zeros()).is_err());
    assert!(ZeroAngularRate::new(s.imu.gyro_bias, mean, Vector3::repeat(-1.0)).is_err());
}
