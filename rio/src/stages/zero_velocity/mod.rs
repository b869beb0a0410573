//! The zero-velocity stage: when a scan's Dopplers say the radar is not moving, the
//! velocity is zero (docs/rio.md, "Zero velocity"). On the ground before take-off and
//! after landing this is what holds the estimate still: the Doppler update alone says
//! "about zero, within the scan's fit", and between scans the IMU noise moves it.
//!
//! A scan is at rest when at least `min_points` detections (the static points, when the
//! Doppler stage found them) are there and their Dopplers are zero within the radar's
//! own noise: `T = Σ dᵢ² / σ_D² ≤ χ²_n(rest_probability)`, with `σ_D` the Doppler noise
//! the Doppler stage has learnt from the data (not floored at the configured σ, but at
//! `doppler_floor_m_s`). At rest `T` is χ²(n); moving at `v`, it grows by about `n |v|² / 3σ_D²`.
//! So the test is as sharp as the radar: on exact Dopplers only a still radar passes, on
//! a radar whose Dopplers are quantised to 0.125 m/s bins (TI's) a radar whose every
//! radial speed rounds to zero. ekf_rio tests `|dᵢ| < 0.05 m/s` for 75 % of the points
//! (Doer and Trommer, 2020), which takes a drone creeping at 0.1 m/s to rest; measured on
//! a noise-free flight, that biased the velocity and multiplied the final drift by 50.
//!
//! The radar's test alone still takes the first and last centimetres per second of a
//! gentle take-off or landing for rest (on the simulated mission it quadrupled the final
//! drift). The IMU is the second witness (stillness.rs): the stage updates only once the
//! IMU windows of the latest `still_scans` radar-rest scans agree, which the acceleration
//! that starts or ends a motion breaks.

mod angular_rate;
mod model;
mod stillness;

pub use angular_rate::ZeroAngularRate;
pub use model::ZeroVelocity;
pub use stillness::ImuStillness;

use crate::estimator::{ScanData, ScanStage, StageContext, StageReport};
use eskf::Result;
use sensors::ImuSample;
use serde::{Deserialize, Serialize};

/// `k` of the stillness test's `floor + k σ`: a window mean within 3σ of the common mean is
/// still (a still IMU fails a window in about 1 of 370 per axis), as the sensors' rest
/// detector tests its sub-windows (docs/imu.md, "Rest detection").
const STILLNESS_SIGMAS: f64 = 3.0;

/// `[zero_velocity]`: when a scan counts as at rest, and how certain that makes the velocity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZeroVelocityConfig {
    /// Run the stage. Default true.
    pub enabled: bool,
    /// Fewest detections to decide on. Default 6.
    pub min_points: usize,
    /// Probability of the rest test (χ² of the Dopplers about zero). Default 0.99.
    pub rest_probability: f64,
    /// Floor of the learnt Doppler σ in the test, m/s. Default 0.001.
    pub doppler_floor_m_s: f64,
    /// σ of the zero velocity, per axis, m/s. Default 0.025 (ekf_rio's).
    pub sigma_m_s: f64,
    /// χ² probability of the update's gate. Default 0.99.
    pub gate_probability: f64,
    /// Radar-rest scans in a row whose IMU windows must agree. Default 15 (1 s at 15 Hz):
    /// a vehicle on the ground rests for seconds, while the slow ends of a gentle
    /// take-off or landing pass both tests for a fraction of one. The rest the filter
    /// started from counts as them (ImuStillness::continue_rest).
    pub still_scans: usize,
    /// Smallest shift of the mean specific force that is motion, m/s². Default 0.02.
    pub accel_shift_floor_m_s2: f64,
    /// Smallest shift of the mean angular rate that is motion, rad/s. Default 0.002.
    pub gyro_shift_floor_rad_s: f64,
    /// At rest, also the zero-angular-rate update: the window's mean gyro reading measures
    /// the gyro bias (stages::zero_velocity::ZeroAngularRate). Default true.
    pub angular_rate: bool,
}

impl Default for ZeroVelocityConfig {
    fn default() -> Self {
        ZeroVelocityConfig {
            enabled: true,
            min_points: 6,
            rest_probability: 0.99,
            doppler_floor_m_s: 0.001,
            sigma_m_s: 0.025,
            gate_probability: 0.99,
            still_scans: 15,
            accel_shift_floor_m_s2: 0.02,
            gyro_shift_floor_rad_s: 0.002,
            angular_rate: true,
        }
    }
}

/// The zero-velocity stage.
#[derive(Clone, Debug)]
pub struct ZeroVelocityStage {
    config: ZeroVelocityConfig,
    stillness: ImuStillness,
}

impl ZeroVelocityStage {
    pub fn new(config: ZeroVelocityConfig) -> Self {
        let c = &config;
        let stillness =
            ImuStillness::new(c.still_scans, c.accel_shift_floor_m_s2, c.gyro_shift_floor_rad_s, STILLNESS_SIGMAS);
        ZeroVelocityStage { config, stillness }
    }

    /// Whether `dopplers` say the radar is at rest, with the learnt Doppler noise `sigma`.
    pub fn at_rest(&self, dopplers: &[f64], sigma: Option<f64>) -> bool {
        let c = &self.config;
        let n = dopplers.len();
        if n < c.min_points.max(1) {
            return false;
        }
        let variance = sigma.unwrap_or(0.0).max(c.doppler_floor_m_s).powi(2);
        let statistic = dopplers.iter().map(|d| d * d).sum::<f64>() / variance;
        statistic <= eskf::chi2::quantile_cached(c.rest_probability, n)
    }
}

impl ScanStage for ZeroVelocityStage {
    fn name(&self) -> &'static str {
        "zero_velocity"
    }

    fn process(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        let dopplers: Vec<f64> = scan.detections().iter().map(|p| p.doppler).collect();
        let radar_rest = self.at_rest(&dopplers, scan.learnt_doppler_sigma);
        let rest = if radar_rest {
            self.stillness.observe(ctx.recent_imu)
        } else {
            self.stillness.radar_moving(ctx.recent_imu);
            false
        };
        report.set("at_rest", f64::from(u8::from(rest)));
        report.set("angular_rate_accepted", 0.0);
        if rest {
            let model = ZeroVelocity::new(ctx.blocks.imu.velocity, self.config.sigma_m_s)?
                .gated(self.config.gate_probability)?;
            report.updates = super::counts(&ctx.filter.update(&model)?);
            self.update_angular_rate(ctx, report)?;
        }
        Ok(())
    }

    /// The rest the filter started from counts as the `still_scans` the IMU test needs: the
    /// scans after the start that still agree with it are at rest at once, so a short rest
    /// before take-off still refines the velocity and the gyro bias.
    fn started_at_rest(&mut self, rest: &[ImuSample]) {
        self.stillness.continue_rest(rest);
    }
}

impl ZeroVelocityStage {
    /// The zero-angular-rate update of the latest IMU window, when configured.
    fn update_angular_rate(&self, ctx: &mut StageContext, report: &mut StageReport) -> Result<()> {
        let Some((mean, sigma)) = self.stillness.latest_gyro().filter(|_| self.config.angular_rate) else {
            return Ok(());
        };
        let model = ZeroAngularRate::new(ctx.blocks.imu.gyro_bias, mean, sigma)?.gated(self.config.gate_probability)?;
        let taken = super::counts(&ctx.filter.update(&model)?);
        report.set("angular_rate_accepted", taken.accepted as f64);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage() -> ZeroVelocityStage {
        ZeroVelocityStage::new(ZeroVelocityConfig::default())
    }

    /// The Dopplers of 30 static points seen by a radar moving at `v` (m/s) along x, the
    /// points spread over ±60° of azimuth.
    fn dopplers(v: f64, noise: &[f64]) -> Vec<f64> {
        (0..30).map(|k| -v * (-1.0 + k as f64 / 14.5).cos() + noise[k % noise.len()]).collect()
    }

    #[test]
    fn the_rest_test_is_as_sharp_as_the_learnt_noise() {
        let s = stage();
        // Exact Dopplers: only a still radar rests, a creeping one (1 cm/s) does not.
        assert!(s.at_rest(&dopplers(0.0, &[0.0]), Some(0.0)));
        assert!(!s.at_rest(&dopplers(0.01, &[0.0]), Some(0.0)));
        // Noise of ±0.05 m/s, learnt as such: rest passes, 0.2 m/s does not.
        let noise = [0.05, -0.05, 0.04, -0.06];
        assert!(s.at_rest(&dopplers(0.0, &noise), Some(0.05)));
        assert!(!s.at_rest(&dopplers(0.2, &noise), Some(0.05)));
        // Too few points to decide.
        assert!(!s.at_rest(&[0.0; 5], Some(0.05)));
    }

    #[test]
    fn the_model_measures_minus_the_velocity_with_an_identity_jacobian() {
        let mut filter = eskf::Filter::new();
        let v = filter.add_block("velocity", nalgebra::Vector3::new(0.1, -0.2, 0.3), &[0.1; 3]).unwrap();
        let model = ZeroVelocity::new(v, 0.025).unwrap();
        eskf::check_jacobians(&model, filter.state(), &Default::default()).unwrap();
        let lin = eskf::MeasurementModel::linearize(&model, filter.state()).unwrap();
        assert_eq!(lin.residual.as_slice(), &[-0.1, 0.2, -0.3]);
        assert!(ZeroVelocity::new(v, 0.0).is_err() && ZeroVelocity::new(v, f64::NAN).is_err());
    }
}
