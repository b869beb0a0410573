//! Monte Carlo check of Q: the covariance propagated with Phi and Q must match
//! the spread of strapdown errors under the noisy IMU synthesiser's noise.

use nalgebra::Vector3;
use sensors::imu::{integrate, propagate, ImuMatrix, ImuNoise, ImuState, IMU_DOF};
use sensors::trajectory::{ideal_imu_samples, NoisyImu, SinusoidTrajectory, Trajectory};
use sensors::Time;

#[test]
fn propagated_covariance_matches_monte_carlo() {
    let traj = SinusoidTrajectory::agile();
    let noise = ImuNoise::default();
    let (rate, secs, runs) = (200.0, 2.0, 400);
    let start = Time::ZERO;
    let k0 = traj.kinematics(0.0);
    let x0 = ImuState { p: k0.p, q: k0.q, v: k0.v, ..ImuState::default() };

    // Covariance from zero along the ideal stream.
    let ideal = ideal_imu_samples(&traj, start, rate, secs);
    let mut cov = ImuMatrix::zeros();
    let mut x = x0;
    for w in ideal.windows(2) {
        let step = propagate(&x, &w[0], &w[1], &noise);
        cov = step.phi * cov * step.phi.transpose() + step.q;
        x = step.state;
    }
    let k_end = traj.kinematics(secs);

    let mut second = ImuMatrix::zeros();
    let mut nees = 0.0;
    let chol = cov.cholesky().expect("propagated covariance is positive definite");
    for seed in 0..runs {
        let mut imu = NoisyImu::new(noise, Vector3::zeros(), Vector3::zeros(), 1000 + seed);
        let samples = imu.samples(&traj, start, rate, secs);
        let mut x = x0;
        for w in samples.windows(2) {
            x = integrate(&x, &w[0], &w[1]);
        }
        let truth = ImuState { p: k_end.p, q: k_end.q, v: k_end.v, b_a: imu.b_a, b_g: imu.b_g };
        let e = truth.boxminus(&x);
        second += e * e.transpose();
        nees += (e.transpose() * chol.solve(&e))[0];
    }
    second /= runs as f64;
    nees /= runs as f64;
    let mut report = String::new();
    for i in 0..IMU_DOF {
        let ratio = second[(i, i)] / cov[(i, i)];
        report += &format!("{ratio:.2} ");
        // 400 runs: a sample variance has a relative sigma of sqrt(2/400) = 7%.
        assert!((0.7..1.4).contains(&ratio), "state {i}: Monte Carlo / predicted variance {ratio:.3}");
    }
    println!("MC/predicted variance ratios: {report}");
    println!("mean NEES {nees:.2} (dimension {IMU_DOF})");
    // Mean NEES of 400 runs has a sigma of sqrt(2 * 15 / 400) = 0.27.
    assert!((13.5..16.5).contains(&nees), "mean NEES {nees}");
}
