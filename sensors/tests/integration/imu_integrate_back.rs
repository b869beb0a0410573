//! A noise-free IMU stream synthesised from a closed-form trajectory must
//! strapdown-integrate back to that trajectory.

use eskf::so3;
use sensors::imu::{integrate, ImuState};
use sensors::trajectory::{ideal_imu_samples, SinusoidTrajectory, Trajectory};
use sensors::Time;

struct Drift {
    pos_m: f64,
    rot_rad: f64,
    vel_mps: f64,
}

fn integrate_back(traj: &SinusoidTrajectory, rate_hz: f64, duration_s: f64) -> Drift {
    let start = Time::from_nanos(1_700_000_000_000_000_000);
    let samples = ideal_imu_samples(traj, start, rate_hz, duration_s);
    let k0 = traj.kinematics(0.0);
    let mut x = ImuState { p: k0.p, q: k0.q, v: k0.v, ..ImuState::default() };
    let mut d = Drift { pos_m: 0.0, rot_rad: 0.0, vel_mps: 0.0 };
    for w in samples.windows(2) {
        x = integrate(&x, &w[0], &w[1]);
        let k = traj.kinematics(w[1].t.seconds_since(start));
        d.pos_m = d.pos_m.max((x.p - k.p).norm());
        d.vel_mps = d.vel_mps.max((x.v - k.v).norm());
        d.rot_rad = d.rot_rad.max(so3::log(&(k.q.inverse() * x.q)).norm());
    }
    d
}

#[test]
fn sinusoid_flight_integrates_back_at_200_hz() {
    let traj = SinusoidTrajectory::flight();
    let d = integrate_back(&traj, 200.0, 10.0);
    println!(
        "200 Hz, 10 s: max position error {:.3e} m, velocity {:.3e} m/s, rotation {:.3e} rad",
        d.pos_m, d.vel_mps, d.rot_rad
    );
    // Measured 2.1e-4 m and 2.3e-6 rad (docs/imu.md); the bounds leave 50% margin.
    assert!(d.pos_m < 3e-4, "position drift {:.3e} m", d.pos_m);
    assert!(d.rot_rad < 3.5e-6, "rotation drift {:.3e} rad", d.rot_rad);
}

#[test]
fn error_shrinks_quadratically_with_the_rate() {
    // Second-order scheme: doubling the rate should cut the drift about fourfold.
    let traj = SinusoidTrajectory::flight();
    let a = integrate_back(&traj, 100.0, 10.0);
    let b = integrate_back(&traj, 200.0, 10.0);
    let c = integrate_back(&traj, 400.0, 10.0);
    println!("position drift 100/200/400 Hz: {:.3e} {:.3e} {:.3e}", a.pos_m, b.pos_m, c.pos_m);
    println!("rotation drift 100/200/400 Hz: {:.3e} {:.3e} {:.3e}", a.rot_rad, b.rot_rad, c.rot_rad);
    assert!(a.pos_m / b.pos_m > 3.0 && b.pos_m / c.pos_m > 3.0);
}

#[test]
fn agile_flight_drift_is_bounded() {
    let traj = SinusoidTrajectory::agile();
    let d = integrate_back(&traj, 200.0, 10.0);
    println!(
        "agile, 200 Hz, 10 s: max position error {:.3e} m, velocity {:.3e} m/s, rotation {:.3e} rad",
        d.pos_m, d.vel_mps, d.rot_rad
    );
    // Measured 1.7e-3 m and 2.8e-5 rad.
    assert!(d.pos_m < 2.5e-3 && d.rot_rad < 4.2e-5);
}
