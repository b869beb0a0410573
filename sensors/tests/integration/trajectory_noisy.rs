//! The noisy IMU synthesiser: determinism and the statistics of its noise.

use nalgebra::Vector3;
use sensors::imu::ImuNoise;
use sensors::trajectory::{ideal_imu_samples, NoisyImu, SinusoidTrajectory, Stationary};
use sensors::Time;

#[test]
fn same_seed_same_data_different_seed_different_data() {
    let traj = SinusoidTrajectory::flight();
    let mk = |seed| NoisyImu::new(ImuNoise::default(), Vector3::zeros(), Vector3::zeros(), seed);
    let a = mk(1).samples(&traj, Time::ZERO, 200.0, 1.0);
    let b = mk(1).samples(&traj, Time::ZERO, 200.0, 1.0);
    let c = mk(2).samples(&traj, Time::ZERO, 200.0, 1.0);
    assert_eq!(a, b);
    assert_ne!(a, c);
    // Zero noise reproduces the ideal stream.
    let ideal = ideal_imu_samples(&traj, Time::ZERO, 200.0, 1.0);
    let z =
        NoisyImu::new(ImuNoise::zero(), Vector3::zeros(), Vector3::zeros(), 3).samples(&traj, Time::ZERO, 200.0, 1.0);
    assert_eq!(z, ideal);
}

#[test]
fn white_noise_and_bias_walk_have_the_modelled_sizes() {
    let noise = ImuNoise::default();
    let rate = 200.0;
    let (b_a, b_g) = (Vector3::new(0.1, -0.2, 0.05), Vector3::new(0.01, 0.0, -0.02));
    // White noise only: per-sample sigma = density * sqrt(rate), mean = bias.
    let white = ImuNoise { accel_bias_random_walk: 0.0, gyro_bias_random_walk: 0.0, ..noise };
    let s = NoisyImu::new(white, b_a, b_g, 11).samples(&Stationary::level(), Time::ZERO, rate, 50.0);
    let n = s.len() as f64;
    let mean_a = s.iter().map(|x| x.accel).sum::<Vector3<f64>>() / n;
    let mean_g = s.iter().map(|x| x.gyro).sum::<Vector3<f64>>() / n;
    assert!((mean_a - Vector3::new(0.0, 0.0, 9.81) - b_a).norm() < 1e-3);
    assert!((mean_g - b_g).norm() < 1e-4);
    let std_a = (s.iter().map(|x| (x.accel.x - mean_a.x).powi(2)).sum::<f64>() / n).sqrt();
    let std_g = (s.iter().map(|x| (x.gyro.z - mean_g.z).powi(2)).sum::<f64>() / n).sqrt();
    assert!((std_a / noise.accel_sample_sigma(rate) - 1.0).abs() < 0.03, "{std_a}");
    assert!((std_g / noise.gyro_sample_sigma(rate) - 1.0).abs() < 0.03, "{std_g}");

    // Bias walk only: after T seconds each axis has moved with sigma walk * sqrt(T).
    let walk = ImuNoise { accel_noise_density: 0.0, gyro_noise_density: 0.0, ..noise };
    let runs = 400;
    let t_end = 4.0;
    let mut m2 = 0.0;
    for seed in 0..runs {
        let mut imu = NoisyImu::new(walk, Vector3::zeros(), Vector3::zeros(), 100 + seed);
        imu.samples(&Stationary::level(), Time::ZERO, rate, t_end);
        m2 += imu.b_a.norm_squared() / 3.0;
    }
    let sigma = (m2 / runs as f64).sqrt();
    let expected = noise.accel_bias_random_walk * t_end.sqrt();
    assert!((sigma / expected - 1.0).abs() < 0.1, "{sigma} vs {expected}");
}
