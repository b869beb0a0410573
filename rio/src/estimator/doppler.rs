//! The Doppler stage of a scan: unwrap, RANSAC, the static points at the scan's own noise
//! level, the Doppler update, and what the scan teaches about the radar's noise
//! (docs/rio.md, "One scan", step 3; docs/rio-models.md, "Radar noise from the data").

use super::{RioEstimator, ScanReport, UpdateCounts};
use crate::config::{DopplerModel, RioConfig};
use crate::doppler::noise_level::ScanResiduals;
use crate::doppler::ransac::estimate_ego_velocity;
use crate::doppler::static_points::{clipped_variance, select_static};
use crate::doppler::unwrap::unwrap_points;
use crate::models::doppler::radar_velocity;
use crate::models::{direction_covariance, DopplerVelocity, EgoVelocity, EgoVelocityNoise, TimeShift};
use eskf::{Result, UpdateReport};
use nalgebra::Vector3;
use sensors::imu::GRAVITY;
use sensors::RadarPoint;

/// Largest spread of a scan's standardised Doppler residuals, relative to the working
/// noise level, that is still a static scene. The working level follows the sensor's
/// (doppler::noise_level) within seconds, so a real scan sits near 1; a chance
/// consensus of clutter, whose Dopplers are spread over metres per second, far above.
const MAX_SCATTER_RATIO: f64 = 3.0;

pub(super) fn counts(r: &UpdateReport) -> UpdateCounts {
    UpdateCounts { accepted: r.accepted_groups(), rejected: r.rejected_groups() }
}

impl RioEstimator {
    /// Unwraps and selects the scan's static points, updates with their Dopplers, and
    /// returns them (None when RANSAC found no ego-velocity).
    pub(super) fn doppler_stage(
        &mut self,
        filtered: &[RadarPoint],
        cfg: &RioConfig,
        report: &mut ScanReport,
    ) -> Result<(Vec<RadarPoint>, Option<Vec<RadarPoint>>)> {
        let (imu, state) = (&self.imu, self.filter.state());
        let v_r =
            radar_velocity(state, imu.velocity, imu.orientation, imu.gyro_bias, &self.extrinsics, &self.last_imu.gyro)?;
        let points = match unwrap_points(filtered, &v_r, &cfg.doppler_unwrap) {
            Ok(u) => {
                report.unwrap = u.counts;
                u.points
            }
            Err(e) => {
                report.warnings.push(format!("Doppler unwrapping skipped: {e}"));
                filtered.to_vec()
            }
        };
        let seed = match estimate_ego_velocity(&points, &cfg.ransac, self.scan_index) {
            Ok(est) => est.inliers,
            Err(e) => {
                report.ransac_failure = Some(e.to_string());
                return Ok((points, None));
            }
        };
        report.ransac_inliers = seed.len();
        let band = eskf::chi2::quantile_cached(cfg.gating.doppler, 1).sqrt();
        let noise = self.working_noise(cfg, clipped_variance(band));
        let (selected, scale) = self.select_static_points(&points, seed, noise.doppler_sigma, band, cfg);
        report.doppler_scale = scale;
        report.static_points = selected.len();
        let inliers: Vec<RadarPoint> = selected.iter().map(|&i| points[i]).collect();
        if scale > MAX_SCATTER_RATIO {
            // No static scene: a chance consensus of clutter. Neither updated nor learnt from.
            report.doppler.rejected = inliers.len();
            report.warnings.push(format!(
                "Doppler residuals {scale:.1} times the working noise level: not a static scene, no Doppler update"
            ));
            return Ok((points, Some(inliers)));
        }
        if cfg.updates.doppler {
            match cfg.updates.doppler_model {
                DopplerModel::PerPoint => {
                    let (gyro, sigma) = (self.last_imu.gyro, cfg.radar.doppler_sigma);
                    let mut model = DopplerVelocity::new(&self.imu, self.extrinsics, gyro, &inliers, sigma)?;
                    model.probability = cfg.gating.doppler;
                    model.point_noise = Some(cfg.radar.point_noise());
                    report.doppler = counts(&self.filter.update(&model)?);
                }
                DopplerModel::BiasCompensated => {
                    self.compensated_doppler_update(&inliers, points.len(), &noise, cfg, report)?;
                }
            }
        }
        Ok((points, Some(inliers)))
    }

    /// RANSAC's consensus `seed` re-selected at the scan's noise level
    /// (doppler::static_points), and the scale of its residuals (1 when not measured).
    /// The selection's shape is the configured one: the scan's own scale sets its width.
    /// (Shaped by the learnt level, a high estimate widens the band, the band admits
    /// clutter, and the clutter raises the estimate: it ran to its cap.)
    fn select_static_points(
        &self,
        points: &[RadarPoint],
        seed: Vec<usize>,
        doppler_sigma: f64,
        band: f64,
        cfg: &RioConfig,
    ) -> (Vec<usize>, f64) {
        let configured = cfg.radar.point_noise();
        let spread = |p: &RadarPoint, v: &Vector3<f64>| {
            let c =
                direction_covariance(&p.position, &configured).map_or(f64::NAN, |s| (v.transpose() * s * v)[(0, 0)]);
            (doppler_sigma.powi(2) + c).sqrt()
        };
        match select_static(points, &seed, &spread, band, cfg.ransac.min_inliers) {
            Some(s) => (s.indices, s.scale),
            None => (seed, 1.0),
        }
    }

    /// The radar noise the Doppler update weighs points with: the learnt level, never
    /// below the configured one (a floor: a sensor cleaner than configured is weighted as
    /// configured, which costs nothing in bias), with the learnt direction noise for the
    /// attenuation and `kept_variance` of the selection's clip.
    fn working_noise(&self, cfg: &RioConfig, kept_variance: f64) -> EgoVelocityNoise {
        let learnt = &self.noise_level;
        let kappa = learnt.direction_scale();
        let working_kappa = kappa.max(1.0);
        EgoVelocityNoise {
            doppler_sigma: learnt.doppler_variance().sqrt().max(cfg.radar.doppler_sigma),
            point_noise: cfg.radar.point_noise().with_angles_scaled(working_kappa.sqrt()),
            direction_scale: kappa / working_kappa,
            kept_variance,
        }
    }

    /// The bias-compensated Doppler update (models::EgoVelocity) of the static points
    /// `inliers` (of `candidates` points), then the scan's residuals into the noise level,
    /// then the reset rule of `gating.doppler_reset_after`.
    fn compensated_doppler_update(
        &mut self,
        inliers: &[RadarPoint],
        candidates: usize,
        noise: &EgoVelocityNoise,
        cfg: &RioConfig,
        report: &mut ScanReport,
    ) -> Result<()> {
        let (imu, ext, state, gyro) = (&self.imu, self.extrinsics, self.filter.state(), self.last_imu.gyro);
        let mut model = match EgoVelocity::from_points_with(state, imu, ext, gyro, inliers, noise) {
            Ok(m) => m,
            Err(e) => {
                report.warnings.push(format!("no Doppler update: {e}"));
                return Ok(());
            }
        };
        model.probability = cfg.gating.doppler;
        model.time_offset = self.time_shift()?;
        // Every static scene teaches the noise level, whether or not the filter agrees with
        // it: its residuals are about its own fit, and learning only from accepted scans
        // would keep the scans whose attenuation the current level under-models out.
        self.learn_noise(inliers, &model, noise.kept_variance, cfg);
        let update = self.filter.update(&model)?;
        report.doppler_nis = update.groups.first().map_or(0.0, |g| g.statistic);
        let mut whole = counts(&update);
        // Only a scan most of whose points agree on one velocity counts against the filter:
        // a scan of clutter is rejected on its own merits.
        let credible = inliers.len() >= 6 && 2 * inliers.len() >= candidates;
        if whole.accepted > 0 {
            self.doppler_rejected_in_a_row = 0;
        } else if credible {
            self.doppler_rejected_in_a_row += 1;
        }
        let reset_after = cfg.gating.doppler_reset_after;
        if reset_after > 0 && self.doppler_rejected_in_a_row >= reset_after {
            whole = self.reset_velocity(&model, report)?;
        }
        report.doppler.accepted = whole.accepted * inliers.len();
        report.doppler.rejected = whole.rejected * inliers.len();
        Ok(())
    }

    /// The velocity changed in a way the IMU model missed: widen its covariance by the
    /// innovation (twice its size, in every direction) and take the scan.
    fn reset_velocity(&mut self, model: &EgoVelocity, report: &mut ScanReport) -> Result<UpdateCounts> {
        let residual = eskf::MeasurementModel::linearize(model, self.filter.state())?.residual;
        let size = residual.iter().map(|r| r * r).sum::<f64>().sqrt();
        let widen = nalgebra::DMatrix::<f64>::identity(3, 3) * (2.0 * size).powi(2);
        self.filter.add_noise(self.imu.velocity, &widen)?;
        let whole = counts(&self.filter.update(model)?);
        report.warnings.push(format!(
            "{} Doppler updates in a row failed the gate: velocity covariance widened by ({:.2} m/s)² and the scan {}",
            self.doppler_rejected_in_a_row,
            2.0 * size,
            if whole.accepted > 0 { "taken" } else { "still rejected" }
        ));
        self.doppler_rejected_in_a_row = 0;
        Ok(whole)
    }

    /// How the radar velocity moves with the time offset at this scan (models::TimeShift):
    /// `dv_R/dt = R_IRᵀ (f − b_a + R_WIᵀ g − ω × R_WIᵀ v)`, the body-frame acceleration of
    /// the IMU seen in the radar frame (the lever arm's `ω̇ × t_IR` is left out: the gyro
    /// does not measure `ω̇`).
    fn time_shift(&self) -> Result<Option<TimeShift>> {
        let Some(block) = self.time_offset else { return Ok(None) };
        let imu = self.imu.read(self.filter.state())?;
        let rotation = self.extrinsics.read(self.filter.state())?.rotation;
        let omega = self.last_imu.gyro - imu.b_g;
        let body_velocity = imu.q.inverse_transform_vector(&imu.v);
        let body_acceleration =
            self.last_imu.accel - imu.b_a + imu.q.inverse_transform_vector(&GRAVITY) - omega.cross(&body_velocity);
        let rate = rotation.inverse_transform_vector(&body_acceleration);
        Ok(Some(TimeShift { block, processed_at: self.radar_time_offset(), rate }))
    }

    /// Adds the scan's residuals about its compensated velocity to the noise level
    /// (doppler::noise_level), the direction terms at the configured angular noise.
    fn learn_noise(&mut self, inliers: &[RadarPoint], model: &EgoVelocity, kept_variance: f64, cfg: &RioConfig) {
        let v = model.compensated().unwrap_or(model.measured);
        if let Some(scan) = ScanResiduals::of(inliers, &v, &cfg.radar.point_noise(), kept_variance) {
            self.noise_level.observe(&scan);
        }
    }
}
