//! Phi against central differences of the integration function, and Q's shape.
//!
//! Each column i of Phi is compared with
//! (integrate(x ⊞ h e_i) ⊟ integrate(x) - (integrate(x ⊞ -h e_i) ⊟ integrate(x))) / 2h,
//! with ⊞/⊟ the project's right perturbation. Step h = 1e-5. Error budget per
//! entry: truncation h^2 |f'''| / 6 ~ 1e-10 (third derivatives are O(10) here) and
//! rounding eps |x| / h ~ 1.1e-16 * 100 / 1e-5 ~ 1e-9 (|x| <= 100 for positions).
//! The tolerance 1e-7 (1 + |Phi_ij|) keeps a factor of ~100 above that budget;
//! a wrong term (e.g. a missing Jr, a sign, a dt) is orders of magnitude larger.

use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;
use sensors::imu::{integrate, propagate, ImuError, ImuNoise, ImuState, IMU_DOF};
use sensors::{ImuSample, Time};

const H: f64 = 1e-5;
const TOL: f64 = 1e-7;

/// Largest |numeric - analytic| / (1 + |analytic|) over all entries.
fn phi_mismatch(x: &ImuState, s0: &ImuSample, s1: &ImuSample) -> (f64, usize, usize) {
    let prop = propagate(x, s0, s1, &ImuNoise::default());
    let y0 = integrate(x, s0, s1);
    assert_eq!(prop.state, y0, "propagate and integrate disagree");
    let mut worst = (0.0, 0, 0);
    for i in 0..IMU_DOF {
        let e = ImuError::ith(i, H);
        let yp = integrate(&x.boxplus(&e), s0, s1).boxminus(&y0);
        let ym = integrate(&x.boxplus(&-e), s0, s1).boxminus(&y0);
        let col = (yp - ym) / (2.0 * H);
        for r in 0..IMU_DOF {
            let a = prop.phi[(r, i)];
            let err = (col[r] - a).abs() / (1.0 + a.abs());
            if err > worst.0 {
                worst = (err, r, i);
            }
        }
    }
    worst
}

fn vec3(range: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-range..range, -range..range, -range..range).prop_map(|(a, b, c)| Vector3::new(a, b, c))
}

/// Rates from exactly zero through near-zero (small-angle series) to 30 rad/s.
fn rate() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![Just(Vector3::zeros()), vec3(1e-7), vec3(1e-3), vec3(2.0), vec3(30.0)]
}

fn state() -> impl Strategy<Value = ImuState> {
    (vec3(50.0), vec3(3.0), vec3(10.0), vec3(0.5), vec3(0.1)).prop_map(|(p, r, v, b_a, b_g)| ImuState {
        p,
        q: UnitQuaternion::from_scaled_axis(r),
        v,
        b_a,
        b_g,
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn phi_matches_numeric_differentiation(
        x in state(),
        g0 in rate(),
        g1 in rate(),
        f0 in vec3(30.0),
        f1 in vec3(30.0),
        dt_ns in prop_oneof![Just(5_000_000i64), 1_000_000i64..50_000_000],
    ) {
        let t0 = Time::from_nanos(1_700_000_000_000_000_000);
        let s0 = ImuSample { t: t0, accel: f0, gyro: g0 };
        let s1 = ImuSample { t: Time::from_nanos(t0.nanos() + dt_ns), accel: f1, gyro: g1 };
        let (err, r, c) = phi_mismatch(&x, &s0, &s1);
        prop_assert!(err < TOL, "Phi[{r},{c}] relative mismatch {err:.3e}");
    }
}

#[test]
fn phi_at_special_points() {
    let t0 = Time::from_nanos(0);
    let t1 = Time::from_nanos(5_000_000);
    let level = ImuState::default();
    let quarter = ImuState { q: UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2), ..level };
    let rest = Vector3::new(0.0, 0.0, 9.81);
    let mut worst: f64 = 0.0;
    for x in [level, quarter] {
        for (g0, g1) in [
            (Vector3::zeros(), Vector3::zeros()),
            (Vector3::new(1e-9, 0.0, 0.0), Vector3::new(0.0, 1e-9, 0.0)),
            (Vector3::new(0.0, 0.0, 6.0), Vector3::new(0.0, 0.0, 6.5)),
            (Vector3::new(20.0, -10.0, 5.0), Vector3::new(-15.0, 25.0, 3.0)),
        ] {
            let s0 = ImuSample { t: t0, accel: rest, gyro: g0 };
            let s1 = ImuSample { t: t1, accel: rest + Vector3::new(1.0, -2.0, 0.5), gyro: g1 };
            let (err, r, c) = phi_mismatch(&x, &s0, &s1);
            assert!(err < TOL, "Phi[{r},{c}] relative mismatch {err:.3e}");
            worst = worst.max(err);
        }
    }
    println!("worst relative Phi mismatch at special points: {worst:.3e}");
}

#[test]
fn q_is_symmetric_psd_and_scales_with_dt() {
    let noise = ImuNoise::default();
    let x = ImuState { q: UnitQuaternion::from_euler_angles(0.2, -0.1, 1.0), ..ImuState::default() };
    let s = |ns: i64, g: f64| ImuSample {
        t: Time::from_nanos(ns),
        accel: Vector3::new(0.5, -0.3, 9.9),
        gyro: Vector3::new(0.3 * g, -0.2, 0.5),
    };
    let q5 = propagate(&x, &s(0, 1.0), &s(5_000_000, 1.1), &noise).q;
    assert_eq!(q5, q5.transpose());
    let eig = q5.symmetric_eigenvalues();
    assert!(eig.min() > -1e-20, "Q not PSD: {}", eig.min());
    // To first order the velocity noise is density^2 * dt and the attitude noise
    // density^2 * dt: doubling dt doubles them.
    let q10 = propagate(&x, &s(0, 1.0), &s(10_000_000, 1.1), &noise).q;
    for k in 3..15 {
        let ratio = q10[(k, k)] / q5[(k, k)];
        assert!((ratio - 2.0).abs() < 0.02, "Q[{k},{k}] ratio {ratio}");
    }
    let v_var = noise.accel_noise_density.powi(2) * 5e-3;
    assert!((q5[(6, 6)] / v_var - 1.0).abs() < 1e-3);
    // Zero interval: no noise, identity transition.
    let z = propagate(&x, &s(0, 1.0), &s(0, 1.0), &noise);
    assert_eq!(z.q, sensors::imu::ImuMatrix::zeros());
    assert_eq!(z.phi, sensors::imu::ImuMatrix::identity());
}

/// Timing, not correctness: `cargo test --release -p rio-sensors --test imu_transition -- --ignored --nocapture`.
#[test]
#[ignore]
fn propagate_timing() {
    let samples = sensors::trajectory::ideal_imu_samples(
        &sensors::trajectory::SinusoidTrajectory::agile(),
        Time::ZERO,
        200.0,
        100.0,
    );
    let noise = ImuNoise::default();
    let mut x = ImuState::default();
    let mut acc = 0.0;
    let t = std::time::Instant::now();
    for w in samples.windows(2) {
        let s = propagate(&x, &w[0], &w[1], &noise);
        acc += s.phi[(0, 3)] + s.q[(6, 6)];
        x = s.state;
    }
    let per = t.elapsed().as_secs_f64() / (samples.len() - 1) as f64;
    println!("propagate: {:.2} us per step ({acc:.1e})", per * 1e6);
}
