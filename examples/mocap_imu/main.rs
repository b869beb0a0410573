//! A second filter on the framework, with no radar: an IMU plus a motion-capture
//! marker. It shows everything a plug-in author needs: blocks from the IMU model,
//! its own measurement model (marker_position.rs), gated updates, and an error
//! report against the truth.
//!
//!     cargo run --release --example mocap_imu

mod marker_position;

use eskf::{Filter, Time};
use marker_position::MarkerPosition;
use nalgebra::Vector3;
use sensors::imu::{init_from_state, ImuBlocks, ImuInterval, ImuNoise, ImuProcessModel, ImuState, InitSigmas};
use sensors::trajectory::{NoisyImu, SinusoidTrajectory, Trajectory};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let truth = SinusoidTrajectory::flight();
    let (imu_rate, mocap_every, duration) = (200.0, 10, 60.0); // mocap at 20 Hz
    let noise = ImuNoise::default();
    let (true_ba, true_bg) = (Vector3::new(0.08, -0.05, 0.12), Vector3::new(0.004, -0.003, 0.002));
    let samples = NoisyImu::new(noise, true_ba, true_bg, 7).samples(&truth, Time::ZERO, imu_rate, duration);
    let lever_arm = Vector3::new(0.10, 0.05, 0.02);
    let mut mocap_noise = sensors::trajectory::GaussianRng::new(11);

    // Start from the first true pose with zero biases, as from a motion-capture fix.
    let k0 = truth.kinematics(0.0);
    let start = ImuState { p: k0.p, q: k0.q, v: k0.v, b_a: Vector3::zeros(), b_g: Vector3::zeros() };
    let mut filter = Filter::new();
    let imu = ImuBlocks::add_to(&mut filter, &init_from_state(Time::ZERO, start, &InitSigmas::default()))?;
    let process = ImuProcessModel::new(imu, noise);

    let (mut sq_pos, mut sq_rot, mut count, mut rejected) = (0.0, 0.0, 0usize, 0usize);
    for (k, pair) in samples.windows(2).enumerate() {
        filter.propagate(&process, &ImuInterval { from: pair[0], to: pair[1] })?;
        if (k + 1) % mocap_every != 0 {
            continue;
        }
        let t = pair[1].t.as_secs_f64();
        let kin = truth.kinematics(t);
        let n = Vector3::new(mocap_noise.normal(), mocap_noise.normal(), mocap_noise.normal()) * 0.005;
        let fix = MarkerPosition {
            position: imu.position,
            orientation: imu.orientation,
            lever_arm,
            measured: kin.p + kin.q * lever_arm + n,
            sigma: 0.005,
        };
        if !filter.update(&fix)?.applied {
            rejected += 1;
        }
        let est = imu.read(filter.state())?;
        sq_pos += (est.p - kin.p).norm_squared();
        sq_rot += est.q.angle_to(&kin.q).powi(2);
        count += 1;
    }
    let est = imu.read(filter.state())?;
    let end = truth.kinematics(samples.last().map(|s| s.t.as_secs_f64()).unwrap_or(0.0));
    println!("IMU + motion-capture marker, {duration} s at {imu_rate} Hz, {count} fixes ({rejected} rejected)");
    println!("  position RMSE      {:.4} m", (sq_pos / count as f64).sqrt());
    println!("  orientation RMSE   {:.3} deg", (sq_rot / count as f64).sqrt().to_degrees());
    println!("  final position err {:.4} m", (est.p - end.p).norm());
    println!("  accel bias error   {:.4} m/s^2 (true {:?})", (est.b_a - true_ba).norm(), true_ba.as_slice());
    println!("  gyro bias error    {:.5} rad/s", (est.b_g - true_bg).norm());
    let sig = filter.sigmas(imu.position)?;
    println!("  final position 1-sigma [{:.4}, {:.4}, {:.4}] m", sig[0], sig[1], sig[2]);
    filter.covariance().check()?;
    Ok(())
}
