//! The level test: a still stretch is rest only if its mean specific force is g
//! and its mean rate is small, both up to a bias (a steady climb or a steady turn
//! keeps the means still, but not at these values).

use super::error::StretchEnd;
use super::windows::Span;
use crate::imu::strapdown::GRAVITY_MAGNITUDE;

#[derive(Clone, Copy, Debug)]
pub struct LevelTest {
    /// Allowed | |mean f| - g | on top of the noise, m/s^2.
    pub accel_allowance: f64,
    /// Allowed |mean w| on top of the noise, rad/s.
    pub gyro_allowance: f64,
    /// How many sigmas of the mean's white noise are allowed besides.
    pub sigmas: f64,
    /// Floors on the per-axis variance of one sample: the configured white noise.
    pub accel_variance_floor: f64,
    pub gyro_variance_floor: f64,
}

impl LevelTest {
    /// Ok if the stretch summarised by `span` may be at rest.
    pub fn check(&self, span: &Span) -> Result<(), StretchEnd> {
        // |f| - g sees the noise along f only: one axis' sigma (the axes' mean).
        let f_sigma = (span.accel.sample_variance(self.accel_variance_floor).mean() / span.accel.n).sqrt();
        let off_by = (span.accel.mean().norm() - GRAVITY_MAGNITUDE).abs();
        let allowed = self.accel_allowance + self.sigmas * f_sigma;
        if off_by > allowed {
            return Err(StretchEnd::NotGravity { off_by, allowed });
        }
        // |w| is the norm of three noisy axes, hence sqrt(3) sigmas.
        let w_sigma = (span.gyro.sample_variance(self.gyro_variance_floor).sum() / span.gyro.n).sqrt();
        let rate = span.gyro.mean().norm();
        let allowed = self.gyro_allowance + self.sigmas * w_sigma;
        if rate > allowed {
            return Err(StretchEnd::Rotating { rate, allowed });
        }
        Ok(())
    }
}
