//! The IMU process model inside the framework: Φ passes the framework's public
//! process-Jacobian checker, and the filter's propagation matches the pure step.

use eskf::{check_process_jacobian, CheckOptions, Filter, Time};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use sensors::imu::{init_from_state, ImuBlocks, ImuInterval, ImuNoise, ImuProcessModel, ImuState, InitSigmas};
use sensors::ImuSample;

fn sample(t_ns: i64, accel: Vector3<f64>, gyro: Vector3<f64>) -> ImuSample {
    ImuSample { t: Time(t_ns), accel, gyro }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 32 } else { 256 }))]
    #[test]
    fn phi_passes_the_framework_checker(
        roll in -1.0..1.0f64, pitch in -1.0..1.0f64, yaw in -3.0..3.0f64,
        v in proptest::array::uniform3(-3.0..3.0f64),
        w0 in proptest::array::uniform3(-2.0..2.0f64), w1 in proptest::array::uniform3(-2.0..2.0f64),
        a0 in proptest::array::uniform3(-15.0..15.0f64), a1 in proptest::array::uniform3(-15.0..15.0f64),
        dt_ms in 1i64..20,
    ) {
        let state = ImuState {
            p: Vector3::new(1.0, -2.0, 0.5),
            q: UnitQuaternion::from_euler_angles(roll, pitch, yaw),
            v: Vector3::from(v),
            b_a: Vector3::new(0.05, -0.02, 0.1),
            b_g: Vector3::new(0.01, 0.0, -0.005),
        };
        let mut filter = Filter::new();
        let blocks = ImuBlocks::add_to(&mut filter, &init_from_state(Time(0), state, &InitSigmas::default())).unwrap();
        let model = ImuProcessModel::new(blocks, ImuNoise::default());
        let step = ImuInterval { from: sample(0, a0.into(), w0.into()), to: sample(dt_ms * 1_000_000, a1.into(), w1.into()) };
        let opts = CheckOptions { step: 1e-5, abs_tol: 1e-6, rel_tol: 1e-6, check_undeclared: false };
        let report = check_process_jacobian(&model, filter.state(), &step, &opts);
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
    }
}

#[test]
fn filter_propagation_matches_the_pure_step_and_stays_symmetric() {
    let state = ImuState {
        p: Vector3::zeros(),
        q: UnitQuaternion::identity(),
        v: Vector3::x(),
        b_a: Vector3::zeros(),
        b_g: Vector3::zeros(),
    };
    let mut filter = Filter::new();
    let blocks = ImuBlocks::add_to(&mut filter, &init_from_state(Time(0), state, &InitSigmas::default())).unwrap();
    let calib = filter.add_block("calibration", Vector3::zeros(), &[0.1; 3]).unwrap();
    let model = ImuProcessModel::new(blocks, ImuNoise::default());
    let g = Vector3::new(0.0, 0.0, 9.81);
    let mut expected = state;
    for k in 0..20 {
        let step = ImuInterval {
            from: sample(k * 5_000_000, g, Vector3::new(0.0, 0.0, 0.3)),
            to: sample((k + 1) * 5_000_000, g, Vector3::new(0.0, 0.0, 0.3)),
        };
        filter.propagate(&model, &step).unwrap();
        expected = sensors::imu::propagate(&expected, &step.from, &step.to, &ImuNoise::default()).state;
    }
    let got = blocks.read(filter.state()).unwrap();
    assert!((got.p - expected.p).norm() < 1e-12 && got.q.angle_to(&expected.q) < 1e-12);
    filter.covariance().check().unwrap();
    assert!(filter.covariance().min_eigenvalue() > 0.0);
    assert_eq!(filter.sigmas(calib).unwrap(), vec![0.1; 3], "calibration untouched by IMU propagation");
    // Going backwards in time is an error that leaves the state alone.
    let back = ImuInterval { from: sample(10, g, Vector3::zeros()), to: sample(5, g, Vector3::zeros()) };
    assert!(filter.propagate(&model, &back).is_err());
    assert_eq!(blocks.read(filter.state()).unwrap().p, got.p);
}
