//! The simulated IMU: [`sensors::trajectory::NoisyImu`] on the flight's exact
//! kinematics, with initial biases drawn from the seed.

use super::error::{Section, SimConfigError};
use super::rng::SimRng;
use nalgebra::Vector3;
use sensors::trajectory::{sample_times, NoisyImu, Trajectory};
use sensors::{ImuNoise, ImuSample, StampedPose, Time};
use serde::{Deserialize, Serialize};

/// The IMU's settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuConfig {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// White-noise densities and bias random walks (continuous time; see sensors::ImuNoise).
    pub noise: ImuNoise,
    /// Initial accelerometer bias, per axis (1 sigma), m/s^2.
    pub accel_bias_sigma_m_s2: f64,
    /// Initial gyroscope bias, per axis (1 sigma), rad/s.
    pub gyro_bias_sigma_rad_s: f64,
    /// Ideal readings: no white noise, no bias, no random walk.
    pub noise_free: bool,
}

impl Default for ImuConfig {
    fn default() -> Self {
        ImuConfig {
            rate_hz: 200.0,
            noise: ImuNoise::default(),
            accel_bias_sigma_m_s2: 0.05,
            gyro_bias_sigma_rad_s: 0.005,
            noise_free: false,
        }
    }
}

impl ImuConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let s = Section("imu");
        let r = self.rate_hz;
        s.check(r.is_finite() && r > 0.0 && r <= 10_000.0, "rate_hz", "in (0, 10000]", r)?;
        let n = &self.noise;
        for (name, x) in [
            ("noise.accel_noise_density", n.accel_noise_density),
            ("noise.gyro_noise_density", n.gyro_noise_density),
            ("noise.accel_bias_random_walk", n.accel_bias_random_walk),
            ("noise.gyro_bias_random_walk", n.gyro_bias_random_walk),
            ("accel_bias_sigma_m_s2", self.accel_bias_sigma_m_s2),
            ("gyro_bias_sigma_rad_s", self.gyro_bias_sigma_rad_s),
        ] {
            s.check(x.is_finite() && x >= 0.0, name, "non-negative", x)?;
        }
        Ok(())
    }
}

/// The truth behind one IMU sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuTruth {
    /// World-frame velocity, m/s.
    pub velocity: Vector3<f64>,
    /// Accelerometer bias in this sample, m/s^2.
    pub accel_bias: Vector3<f64>,
    /// Gyroscope bias in this sample, rad/s.
    pub gyro_bias: Vector3<f64>,
}

/// The IMU stream with its truth and the ground-truth poses at the same instants.
pub struct ImuStreams {
    pub samples: Vec<ImuSample>,
    pub truth: Vec<ImuTruth>,
    pub poses: Vec<StampedPose>,
}

/// Samples `traj` from its time 0 (stamped `start`) for `duration_s`.
pub fn simulate_imu<T: Trajectory + ?Sized>(
    traj: &T,
    start: Time,
    duration_s: f64,
    cfg: &ImuConfig,
    seed: u64,
) -> ImuStreams {
    let mut rng = SimRng::new(seed);
    let (noise, b_a, b_g) = if cfg.noise_free {
        (ImuNoise::zero(), Vector3::zeros(), Vector3::zeros())
    } else {
        let mut draw = |sigma: f64| Vector3::new(rng.normal(), rng.normal(), rng.normal()) * sigma;
        let b_a = draw(cfg.accel_bias_sigma_m_s2);
        (cfg.noise, b_a, draw(cfg.gyro_bias_sigma_rad_s))
    };
    let mut imu = NoisyImu::new(noise, b_a, b_g, rng.next_seed());
    let dt = 1.0 / cfg.rate_hz;
    let mut out = ImuStreams { samples: Vec::new(), truth: Vec::new(), poses: Vec::new() };
    for (t, s) in sample_times(start, cfg.rate_hz, duration_s) {
        let k = traj.kinematics(s);
        let sample = if cfg.noise_free { k.ideal_sample(t) } else { imu.corrupt(&k.ideal_sample(t), dt) };
        out.samples.push(sample);
        out.truth.push(ImuTruth { velocity: k.v, accel_bias: imu.b_a, gyro_bias: imu.b_g });
        out.poses.push(k.pose(t));
    }
    out
}
