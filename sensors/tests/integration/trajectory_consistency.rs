//! Each trajectory's closed-form derivatives against central differences of its
//! own lower-order quantities. Step 1e-5 s: truncation h^2/6 |x'''| ~ 1e-9 for the
//! fastest terms (|x'''| ~ 500 at 1.1 Hz for angles), rounding eps |x| / h ~ 1e-10.

use eskf::so3;
use nalgebra::{UnitQuaternion, Vector3};
use sensors::trajectory::{
    ideal_imu_samples, sample_times, Sinusoid, SinusoidChannel, SinusoidTrajectory, Stationary, Trajectory,
};
use sensors::Time;

const H: f64 = 1e-5;
const TOL: f64 = 1e-7;

fn check(traj: &dyn Trajectory, name: &str) {
    for i in 0..40 {
        let t = -3.0 + 0.37 * i as f64;
        let k = traj.kinematics(t);
        let (kp, km) = (traj.kinematics(t + H), traj.kinematics(t - H));
        let d = |a: Vector3<f64>, b: Vector3<f64>| (a - b) / (2.0 * H);
        let close = |num: Vector3<f64>, ana: Vector3<f64>, what: &str| {
            let err = (num - ana).norm() / (1.0 + ana.norm());
            assert!(err < TOL, "{name} t={t}: {what} numeric {num:?} analytic {ana:?} (rel {err:.2e})");
        };
        close(d(kp.p, km.p), k.v, "velocity = dp/dt");
        close(d(kp.v, km.v), k.a, "acceleration = dv/dt");
        // w = vee(R^T dR/dt): the body-frame increments to t +- h.
        let rate = d(so3::log(&(k.q.inverse() * kp.q)), so3::log(&(k.q.inverse() * km.q)));
        close(rate, k.w, "body rate = vee(R^T dR/dt)");
        close(d(kp.w, km.w), k.w_dot, "angular acceleration = dw/dt");
        assert!((k.q.quaternion().norm() - 1.0).abs() < 1e-12);
    }
}

#[test]
fn sinusoid_trajectories_are_self_consistent() {
    check(&SinusoidTrajectory::flight(), "flight");
    check(&SinusoidTrajectory::agile(), "agile");
    // Large angles and pitch through +-90 deg: the Euler-rate map must stay right.
    let s = Sinusoid::new;
    let wild = SinusoidTrajectory {
        x: SinusoidChannel::new(1.0, 0.5, vec![s(3.0, 0.2, 0.1)]),
        y: SinusoidChannel::constant(-2.0),
        z: SinusoidChannel::new(0.0, -0.1, vec![s(1.0, 0.5, 0.0)]),
        roll: SinusoidChannel::new(0.5, 0.3, vec![s(1.2, 0.3, 0.0)]),
        pitch: SinusoidChannel::new(0.0, 0.0, vec![s(2.0, 0.15, 0.7)]),
        yaw: SinusoidChannel::new(-1.0, 1.0, vec![s(0.8, 0.4, 2.0)]),
    };
    check(&wild, "wild");
}

#[test]
fn stationary_is_at_rest_and_reads_gravity() {
    let tilt = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.0);
    let st = Stationary::new(Vector3::new(1.0, 2.0, 3.0), tilt);
    check(&st, "stationary");
    let f = Stationary::level().kinematics(5.0).specific_force();
    assert!((f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-15, "{f:?}");
    // Tilted: the reading is gravity's reaction in the body frame.
    let f = st.kinematics(0.0).specific_force();
    assert!((tilt * f - Vector3::new(0.0, 0.0, 9.81)).norm() < 1e-12);
}

#[test]
fn sample_times_are_exact_nanoseconds() {
    let start = Time::from_nanos(1_700_000_000_000_000_001);
    let times: Vec<_> = sample_times(start, 200.0, 10.0).collect();
    assert_eq!(times.len(), 2001);
    assert!(times.windows(2).all(|w| w[1].0.nanos() - w[0].0.nanos() == 5_000_000));
    assert_eq!(times[2000].1, 10.0);
    // A rate that does not divide a second: intervals of 3333333 or 3333334 ns, no drift.
    let t3: Vec<_> = sample_times(Time::ZERO, 300.0, 1.0).collect();
    assert_eq!(t3.len(), 301);
    assert_eq!(t3[300].0.nanos(), 1_000_000_000);
    let samples = ideal_imu_samples(&SinusoidTrajectory::flight(), start, 200.0, 1.0);
    assert_eq!(samples.len(), 201);
    assert_eq!(samples[0].t, start);
}
