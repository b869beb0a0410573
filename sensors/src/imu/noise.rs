//! Continuous-time IMU noise densities.

use serde::{Deserialize, Serialize};

/// White-noise densities and bias random walks of an IMU, per axis, all axes
/// equal and independent. These are continuous-time densities (Kalibr/OpenVINS
/// convention): a sample taken at period dt carries white noise of standard
/// deviation `density / sqrt(dt)`, and a bias changes by `walk * sqrt(dt)` per step.
///
/// The defaults are consumer grade (Pixhawk-class MEMS, e.g. ICM-20689/BMI055
/// as flown in the paper), taken a few times above the datasheet values, as is
/// usual, to absorb vibration and unmodelled errors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ImuNoise {
    /// Accelerometer white noise, m/s^2/sqrt(Hz) (= m/s/sqrt(s): velocity random walk).
    pub accel_noise_density: f64,
    /// Gyroscope white noise, rad/s/sqrt(Hz) (= rad/sqrt(s): angle random walk).
    pub gyro_noise_density: f64,
    /// Accelerometer bias random walk, m/s^3/sqrt(Hz): the bias drifts by this * sqrt(t).
    pub accel_bias_random_walk: f64,
    /// Gyroscope bias random walk, rad/s^2/sqrt(Hz): the bias drifts by this * sqrt(t).
    pub gyro_bias_random_walk: f64,
}

impl Default for ImuNoise {
    fn default() -> Self {
        ImuNoise {
            accel_noise_density: 2.0e-3,
            gyro_noise_density: 2.0e-4,
            accel_bias_random_walk: 3.0e-3,
            gyro_bias_random_walk: 2.0e-5,
        }
    }
}

impl ImuNoise {
    /// A noise model with every density zero: the ideal IMU of the synthetic tests.
    pub fn zero() -> Self {
        ImuNoise {
            accel_noise_density: 0.0,
            gyro_noise_density: 0.0,
            accel_bias_random_walk: 0.0,
            gyro_bias_random_walk: 0.0,
        }
    }

    /// Per-sample accelerometer white-noise standard deviation at `rate_hz`, m/s^2.
    pub fn accel_sample_sigma(&self, rate_hz: f64) -> f64 {
        self.accel_noise_density * rate_hz.sqrt()
    }

    /// Per-sample gyroscope white-noise standard deviation at `rate_hz`, rad/s.
    pub fn gyro_sample_sigma(&self, rate_hz: f64) -> f64 {
        self.gyro_noise_density * rate_hz.sqrt()
    }
}
