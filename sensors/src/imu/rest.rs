//! Detection of a stretch of samples at rest.

use super::noise::ImuNoise;
use super::strapdown::GRAVITY_MAGNITUDE;
use crate::data::ImuSample;
use eskf::Time;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Thresholds of the rest detector.
///
/// A sample is *quiet* when | |f| - g | <= k sigma_a + accel_allowance and
/// |w| <= k sqrt(3) sigma_w + gyro_allowance, where sigma_a, sigma_w are the
/// per-sample white-noise deviations of the [`ImuNoise`] at the stream's rate
/// (density * sqrt(rate)); the sqrt(3) is because |w| is the norm of three noisy
/// axes, while |f| - g only sees the noise along f. The allowances absorb what
/// the white-noise model does not hold: the biases (a norm error of |b_a|,
/// a rate of |b_g|) and vibration. A rest period is the first run of
/// consecutive quiet samples spanning at least `min_duration_s`.
///
/// A slow rotation below the gyro threshold, or a slow translation whose |f|
/// stays near g, would pass as rest: acceptable before take-off, where this is used.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RestDetector {
    /// Minimum span of a rest period, s.
    pub min_duration_s: f64,
    /// k: how many white-noise sigmas a quiet sample may deviate.
    pub sigma_factor: f64,
    /// Extra tolerance on | |f| - g |, m/s^2 (bias, vibration).
    pub accel_allowance: f64,
    /// Extra tolerance on |w|, rad/s (bias, vibration).
    pub gyro_allowance: f64,
}

impl Default for RestDetector {
    fn default() -> Self {
        RestDetector { min_duration_s: 1.0, sigma_factor: 5.0, accel_allowance: 0.3, gyro_allowance: 0.03 }
    }
}

/// A detected rest period: samples `first..=last` of the input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestPeriod {
    pub first: usize,
    pub last: usize,
    pub start: Time,
    pub end: Time,
}

/// Why no rest period or initial state could be found.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InitError {
    #[error("need at least 2 IMU samples to detect rest, got {0}")]
    TooFewSamples(usize),
    #[error("IMU timestamps are not strictly increasing at sample {0}")]
    UnorderedSamples(usize),
    #[error("no rest period of {needed_s:.2} s found: the longest quiet stretch lasts {longest_s:.3} s (accel tolerance {accel_tol:.3} m/s^2, gyro tolerance {gyro_tol:.4} rad/s)")]
    NoRestPeriod { needed_s: f64, longest_s: f64, accel_tol: f64, gyro_tol: f64 },
    #[error("the rest-period statistics gave a covariance that is not positive definite")]
    Degenerate,
}

impl RestDetector {
    /// Per-sample tolerances (accel, gyro) for a stream at `rate_hz`.
    pub fn tolerances(&self, noise: &ImuNoise, rate_hz: f64) -> (f64, f64) {
        let k = self.sigma_factor;
        (
            k * noise.accel_sample_sigma(rate_hz) + self.accel_allowance,
            k * 3f64.sqrt() * noise.gyro_sample_sigma(rate_hz) + self.gyro_allowance,
        )
    }

    /// Finds the first rest period in `samples`. The rate is the stream's mean rate.
    pub fn detect(&self, samples: &[ImuSample], noise: &ImuNoise) -> Result<RestPeriod, InitError> {
        let n = samples.len();
        if n < 2 {
            return Err(InitError::TooFewSamples(n));
        }
        if let Some(i) = samples.windows(2).position(|w| w[1].t <= w[0].t) {
            return Err(InitError::UnorderedSamples(i + 1));
        }
        let rate = (n - 1) as f64 / samples[n - 1].t.seconds_since(samples[0].t);
        let (accel_tol, gyro_tol) = self.tolerances(noise, rate);
        let quiet =
            |s: &ImuSample| (s.accel.norm() - GRAVITY_MAGNITUDE).abs() <= accel_tol && s.gyro.norm() <= gyro_tol;
        let mut longest_s: f64 = 0.0;
        let mut run_start: Option<usize> = None;
        // i == n closes a run that lasts to the end of the stream.
        for i in 0..=n {
            let q = i < n && quiet(&samples[i]);
            match (q, run_start) {
                (true, None) => run_start = Some(i),
                (false, Some(first)) => {
                    let last = i - 1;
                    let span = samples[last].t.seconds_since(samples[first].t);
                    if span >= self.min_duration_s {
                        return Ok(RestPeriod { first, last, start: samples[first].t, end: samples[last].t });
                    }
                    longest_s = longest_s.max(span);
                    run_start = None;
                }
                _ => {}
            }
        }
        Err(InitError::NoRestPeriod { needed_s: self.min_duration_s, longest_s, accel_tol, gyro_tol })
    }
}
