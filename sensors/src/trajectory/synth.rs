//! IMU sample streams synthesised from a trajectory: ideal, or with the noise model.

use super::{GaussianRng, Trajectory};
use crate::data::ImuSample;
use crate::imu::ImuNoise;
use eskf::Time;
use nalgebra::Vector3;

/// Sample times from `start` at `rate_hz` covering `duration_s` (both ends
/// included), rounded to whole nanoseconds from `start` so that intervals do
/// not accumulate rounding. Yields (time, seconds since start).
pub fn sample_times(start: Time, rate_hz: f64, duration_s: f64) -> impl Iterator<Item = (Time, f64)> {
    let n = (duration_s * rate_hz + 1e-9).floor() as i64;
    (0..=n).map(move |k| {
        let ns = (k as f64 * 1e9 / rate_hz).round() as i64;
        (Time(start.0 + ns), ns as f64 * 1e-9)
    })
}

/// Noise-free, bias-free samples of `traj` at `rate_hz`; the sample at `start`
/// reads the trajectory at its time 0.
pub fn ideal_imu_samples<T: Trajectory + ?Sized>(
    traj: &T,
    start: Time,
    rate_hz: f64,
    duration_s: f64,
) -> Vec<ImuSample> {
    sample_times(start, rate_hz, duration_s).map(|(t, s)| traj.kinematics(s).ideal_sample(t)).collect()
}

/// A simulated IMU: the ideal readings plus white noise and random-walk biases
/// drawn from an [`ImuNoise`], deterministic for a given seed.
///
/// A sample after an interval dt gets white noise of sigma density/sqrt(dt)
/// (the discrete equivalent of the continuous density at that rate) on top of
/// the current biases; then each bias steps by walk*sqrt(dt)*N(0,1). This is
/// the measurement model f_meas = f + b_a + n_a, w_meas = w + b_g + n_g.
#[derive(Clone, Debug)]
pub struct NoisyImu {
    pub noise: ImuNoise,
    /// Current accelerometer bias (the truth a filter should estimate), m/s^2.
    pub b_a: Vector3<f64>,
    /// Current gyroscope bias, rad/s.
    pub b_g: Vector3<f64>,
    rng: GaussianRng,
    last: Option<Time>,
}

impl NoisyImu {
    pub fn new(noise: ImuNoise, b_a: Vector3<f64>, b_g: Vector3<f64>, seed: u64) -> Self {
        NoisyImu { noise, b_a, b_g, rng: GaussianRng::new(seed), last: None }
    }

    /// Corrupts one ideal sample. `nominal_dt` (s) sets the white-noise level
    /// of the first sample, which has no predecessor.
    pub fn corrupt(&mut self, ideal: &ImuSample, nominal_dt: f64) -> ImuSample {
        let dt = match self.last {
            Some(prev) if ideal.t > prev => ideal.t.seconds_since(prev),
            _ => nominal_dt,
        };
        if let Some(prev) = self.last {
            // Biases walk over the interval that just ended.
            if ideal.t > prev {
                let sq = dt.sqrt();
                self.b_a += self.rng.normal3(self.noise.accel_bias_random_walk * sq);
                self.b_g += self.rng.normal3(self.noise.gyro_bias_random_walk * sq);
            }
        }
        self.last = Some(ideal.t);
        let inv_sq = 1.0 / dt.sqrt();
        ImuSample {
            t: ideal.t,
            accel: ideal.accel + self.b_a + self.rng.normal3(self.noise.accel_noise_density * inv_sq),
            gyro: ideal.gyro + self.b_g + self.rng.normal3(self.noise.gyro_noise_density * inv_sq),
        }
    }

    /// Noisy samples of `traj` at `rate_hz`, as [`ideal_imu_samples`] plus noise.
    pub fn samples<T: Trajectory + ?Sized>(
        &mut self,
        traj: &T,
        start: Time,
        rate_hz: f64,
        duration_s: f64,
    ) -> Vec<ImuSample> {
        sample_times(start, rate_hz, duration_s)
            .map(|(t, s)| self.corrupt(&traj.kinematics(s).ideal_sample(t), 1.0 / rate_hz))
            .collect()
    }
}
