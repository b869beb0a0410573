//! The Doppler stage of a scan: unwrap, RANSAC, the static points at the scan's own noise
//! level, the Doppler update, and what the scan teaches about the radar's noise
//! (docs/rio.md, "One scan", step 3; docs/rio-models.md, "Radar noise from the data").

use super::counts;
use crate::config::{DopplerModel, RadarNoiseConfig, RioConfig};
use crate::doppler::direction_prior::DirectionPrior;
use crate::doppler::field_of_view::{AngleGates, FieldOfView};
use crate::doppler::noise_level::{DopplerNoiseLevel, ScanResiduals, MAX_DIRECTION_SCALE, MAX_PREDICTION_EXCESS};
use crate::doppler::ransac::{estimate_ego_velocity, EgoVelocityEstimate, RansacConfig};
use crate::doppler::static_points::{agreeing, clipped_variance, select_static, StaticSelection};
use crate::doppler::unwrap::{unwrap_points, DopplerUnwrapConfig};
use crate::estimator::{EstimatorWarning, ScanData, ScanStage, StageContext, StageReport, UpdateCounts};
use crate::matching::merge::merge_close_detections;
use crate::models::doppler::radar_velocity;
use crate::models::{
    direction_covariance, DopplerRow, DopplerVelocity, EgoVelocity, EgoVelocityNoise, PointNoise, SphericalSigmas,
    TimeShift,
};
use crate::preprocess::PointFilterConfig;
use eskf::Result;
use nalgebra::Vector3;
use sensors::imu::GRAVITY;
use sensors::RadarPoint;

/// Largest spread of a scan's standardised Doppler residuals, relative to the working
/// noise level, that is still a static scene. The working level follows the sensor's
/// (doppler::noise_level) within seconds, so a real scan sits near 1; a chance
/// consensus of clutter, whose Dopplers are spread over metres per second, far above.
const MAX_SCATTER_RATIO: f64 = 3.0;

/// A scan counts against the filter in the reset test only with this many RANSAC inliers
/// (the default `ransac.min_inliers`: a lower configured minimum lets more scans be
/// fused, not reset the velocity)...
const CREDIBLE_MIN_INLIERS: usize = 6;
/// ...and when they are at least this share of its candidate points: a scan most of whose
/// points disagree with its consensus is clutter, rejected on its own merits.
const CREDIBLE_MIN_INLIER_SHARE: f64 = 0.5;
/// The reset widens the velocity covariance to this many times the innovation's size, in
/// every direction: wide enough that the scan's own update, gated against it, is taken.
const RESET_WIDENING: f64 = 2.0;

/// The bias-compensated model hands over to the direction-calibrated one when the learnt
/// angular variance has exceeded its cap ([`MAX_DIRECTION_SCALE`], twice the configured σ)
/// by this factor (σ 2.45 times the configured: halfway, in σ, to three times), and takes
/// over again once it is back under the cap.
const HAND_OVER_ABOVE: f64 = 1.5;
/// ...for this long, s. At its first moving scans the level can run high for a moment (half
/// a second at 12 times the configured variance on the mission at half the noise, seed 48).
const HAND_OVER_AFTER_S: f64 = 1.0;

/// What the Doppler stage is configured with (sections of [`RioConfig`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DopplerStageConfig {
    /// `[updates] doppler`: update the filter (the static points are found either way).
    pub update: bool,
    pub model: DopplerModel,
    pub radar: RadarNoiseConfig,
    pub unwrap: DopplerUnwrapConfig,
    pub ransac: RansacConfig,
    /// `[gating] doppler`.
    pub gate_probability: f64,
    /// `[updates] doppler_reset_after_scans`.
    pub reset_after: usize,
    /// `[association] merge_within`: the static points published to the matching stages are
    /// merged this close (rio::matching::merge).
    pub merge_within: f64,
    /// `[preprocess]`: the angle gates, and whether the static scene may move them
    /// (doppler::field_of_view).
    pub preprocess: PointFilterConfig,
}

impl DopplerStageConfig {
    pub fn from_config(config: &RioConfig) -> Self {
        DopplerStageConfig {
            update: config.updates.doppler,
            model: config.updates.doppler_model,
            radar: config.radar.clone(),
            unwrap: config.doppler_unwrap.clone(),
            ransac: config.ransac.clone(),
            gate_probability: config.gating.doppler,
            reset_after: config.updates.doppler_reset_after_scans,
            merge_within: config.association.merge_within,
            preprocess: config.preprocess.clone(),
        }
    }
}

/// The Doppler stage: finds the scan's static points (every later radar stage matches
/// those) and updates the filter with their Dopplers.
#[derive(Clone, Debug)]
pub struct DopplerStage {
    config: DopplerStageConfig,
    /// The radar's noise as its Doppler residuals show it (doppler::noise_level).
    noise_level: DopplerNoiseLevel,
    /// Scans in a row whose Doppler update failed its gate (`updates.doppler_reset_after_scans`).
    rejected_in_a_row: usize,
    /// Where the static points are measured (doppler::direction_prior).
    directions: DirectionPrior,
    /// The bias-compensated model has handed over to the direction-calibrated one: the
    /// learnt angular noise is beyond what its first-order attenuation models.
    beyond_first_order: bool,
    /// Since when the learnt angular noise has been beyond the hand-over level (None: it is not).
    above_since: Option<eskf::Time>,
    /// The field of view the static scenes show (None: the configured gates hold).
    field_of_view: Option<FieldOfView>,
}

impl DopplerStage {
    pub fn new(config: DopplerStageConfig) -> Self {
        let mut noise_level =
            DopplerNoiseLevel::new(config.radar.doppler_sigma_m_s, config.radar.typical_direction_term());
        if config.model == DopplerModel::DirectionCalibrated {
            // Before the first motion the angular noise is unknown; this model loses more by
            // under-correcting the take-off than by over-correcting it (docs/rio-models.md).
            noise_level = noise_level.starting_at_direction_scale(MAX_DIRECTION_SCALE);
        }
        let directions = DirectionPrior::new();
        let field_of_view = match (config.preprocess.learn_field_of_view, config.radar.point_noise()) {
            (true, PointNoise::Spherical(s)) => {
                Some(FieldOfView::new(&config.preprocess, s.azimuth.to_degrees(), s.elevation.to_degrees()))
            }
            _ => None,
        };
        DopplerStage {
            config,
            noise_level,
            rejected_in_a_row: 0,
            directions,
            beyond_first_order: false,
            above_since: None,
            field_of_view,
        }
    }

    /// The radar noise learnt so far: Doppler σ (m/s) and the ratio of the true angular σ
    /// to the configured one, beyond what the attenuation models included
    /// (docs/rio-models.md, "Radar noise from the data").
    pub fn learnt_noise(&self) -> (f64, f64) {
        let level = &self.noise_level;
        (level.doppler_variance().sqrt(), level.learnt_direction_scale().sqrt())
    }
}

impl ScanStage for DopplerStage {
    fn name(&self) -> &'static str {
        "doppler"
    }

    fn process(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        for key in ["ransac_inliers", "static_points", "doppler_scale", "doppler_nis", "direction_calibrated"] {
            report.set(key, 0.0);
        }
        self.admit_within_learnt_gates(scan, report);
        if self.config.model != DopplerModel::PerPoint {
            self.directions.observe(&scan.points, &scan.outside_angles);
        }
        let predicted = self.predicted_radar_velocity(ctx)?;
        scan.points = self.unwrap(&predicted, &scan.points, report);
        let ransac = match estimate_ego_velocity(&scan.points, &self.config.ransac, ctx.scan_index) {
            Ok(est) => est,
            Err(e) => {
                report.note = Some(e.to_string());
                return self.finish_report(report);
            }
        };
        report.set("ransac_inliers", ransac.inliers.len() as f64);
        let band = eskf::chi2::quantile_cached(self.config.gate_probability, 1).sqrt();
        let noise = self.working_noise(clipped_variance(band));
        scan.learnt_doppler_sigma = Some(self.learnt_noise().0);
        let selection = self.select_static_points(&scan.points, &ransac, noise.doppler_sigma, band);
        report.set("doppler_scale", selection.scale);
        report.set("static_points", selection.indices.len() as f64);
        let inliers: Vec<RadarPoint> = selection.indices.iter().map(|&i| scan.points[i]).collect();
        let candidates = scan.points.len();
        let detections = merge_close_detections(&inliers, &self.config.radar.point_noise(), self.config.merge_within)?;
        scan.set_static_points(Some(detections));
        if selection.scale > MAX_SCATTER_RATIO {
            // No static scene: a chance consensus of clutter. Neither updated nor learnt from.
            report.updates.rejected = inliers.len();
            report.warnings.push(EstimatorWarning::NotStaticScene { scale: selection.scale });
            return self.finish_report(report);
        }
        self.learn_field_of_view(&predicted, &scan.outside_angles, &inliers, &selection, noise.doppler_sigma, band);
        if self.config.update {
            self.update(ctx, &inliers, candidates, &noise, report)?;
        }
        self.finish_report(report)
    }
}

impl DopplerStage {
    /// The learnt noise, into the report.
    fn finish_report(&self, report: &mut StageReport) -> Result<()> {
        let (sigma, scale) = self.learnt_noise();
        report.set("learnt_doppler_sigma", sigma);
        report.set("learnt_angle_scale", scale);
        Ok(())
    }

    /// Moves the detections beyond the configured angle gates but within the learnt ones
    /// (doppler::field_of_view) among the scan's points, and reports the gates.
    fn admit_within_learnt_gates(&self, scan: &mut ScanData, report: &mut StageReport) {
        let configured = AngleGates {
            azimuth_deg: self.config.preprocess.max_abs_azimuth_deg,
            elevation_deg: self.config.preprocess.max_abs_elevation_deg,
        };
        let gates = self.field_of_view.as_ref().map_or(configured, FieldOfView::gates);
        report.set("azimuth_gate_deg", gates.azimuth_deg);
        report.set("elevation_gate_deg", gates.elevation_deg);
        if gates != configured {
            let (admitted, beyond): (Vec<RadarPoint>, _) =
                std::mem::take(&mut scan.outside_angles).into_iter().partition(|p| gates.admit(p));
            scan.outside_angles = beyond;
            scan.points.extend(admitted);
        }
    }

    /// The radar velocity the filter predicts at the scan (radar frame).
    fn predicted_radar_velocity(&self, ctx: &StageContext) -> Result<Vector3<f64>> {
        let (imu, state) = (&ctx.blocks.imu, ctx.filter.state());
        radar_velocity(
            state,
            imu.velocity,
            imu.orientation,
            imu.gyro_bias,
            &ctx.blocks.extrinsics,
            &ctx.imu_smoothed.gyro,
        )
    }

    /// The points with their Dopplers unwrapped against the predicted radar velocity (the
    /// points as they were when unwrapping is impossible, with a warning).
    fn unwrap(&self, predicted: &Vector3<f64>, points: &[RadarPoint], report: &mut StageReport) -> Vec<RadarPoint> {
        match unwrap_points(points, predicted, &self.config.unwrap) {
            Ok(u) => {
                report.set("unwrap_realiased", u.counts.realiased as f64);
                u.points
            }
            Err(e) => {
                report.warnings.push(EstimatorWarning::DopplerUnwrapSkipped { error: e });
                points.to_vec()
            }
        }
    }

    /// Adds the scan's static scene to the field of view (doppler::field_of_view): its
    /// static points `inliers` and those of the detections `beyond` the gates that agree
    /// with its velocity.
    fn learn_field_of_view(
        &mut self,
        predicted: &Vector3<f64>,
        beyond: &[RadarPoint],
        inliers: &[RadarPoint],
        selection: &StaticSelection,
        doppler_sigma: f64,
        band: f64,
    ) {
        let Some(mut fov) = self.field_of_view.take() else { return };
        fov.observe(inliers, &self.static_beyond_gate(predicted, beyond, selection, doppler_sigma, band));
        self.field_of_view = Some(fov);
    }

    /// The detections beyond the angle gates that belong to the static scene: unwrapped as
    /// the scan's points are, within the selection's band of its velocity.
    fn static_beyond_gate(
        &self,
        predicted: &Vector3<f64>,
        beyond: &[RadarPoint],
        selection: &StaticSelection,
        doppler_sigma: f64,
        band: f64,
    ) -> Vec<RadarPoint> {
        let unwrapped =
            unwrap_points(beyond, predicted, &self.config.unwrap).map_or_else(|_| beyond.to_vec(), |u| u.points);
        let spread = self.residual_spread(doppler_sigma);
        let agree = agreeing(&unwrapped, &selection.velocity, &spread, band * selection.scale);
        agree.iter().map(|&i| unwrapped[i]).collect()
    }

    /// A point's predicted Doppler residual σ at a radar velocity: the Doppler noise and
    /// its direction's, at the configured angular noise.
    fn residual_spread(&self, doppler_sigma: f64) -> impl Fn(&RadarPoint, &Vector3<f64>) -> f64 {
        let configured = self.config.radar.point_noise();
        move |p: &RadarPoint, v: &Vector3<f64>| {
            let c =
                direction_covariance(&p.position, &configured).map_or(f64::NAN, |s| (v.transpose() * s * v)[(0, 0)]);
            (doppler_sigma.powi(2) + c).sqrt()
        }
    }

    /// RANSAC's consensus re-selected at the scan's noise level (doppler::static_points),
    /// with the scale of its residuals (RANSAC's inliers, velocity and scale 1 where the
    /// selection finds none). The selection's shape is the configured one: the scan's own
    /// scale sets its width. (Shaped by the learnt level, a high estimate widens the band,
    /// the band admits clutter, and the clutter raises the estimate: it ran to its cap.)
    fn select_static_points(
        &self,
        points: &[RadarPoint],
        ransac: &EgoVelocityEstimate,
        doppler_sigma: f64,
        band: f64,
    ) -> StaticSelection {
        let spread = self.residual_spread(doppler_sigma);
        select_static(points, &ransac.inliers, &spread, band, self.config.ransac.min_inliers).unwrap_or_else(|| {
            StaticSelection { indices: ransac.inliers.clone(), velocity: ransac.velocity, scale: 1.0 }
        })
    }

    /// The radar noise the Doppler update weighs points with: the learnt level, never
    /// below the configured one (a floor: a sensor cleaner than configured is weighted as
    /// configured, which costs nothing in bias), with the learnt direction noise for the
    /// attenuation and `kept_variance` of the selection's clip.
    fn working_noise(&self, kept_variance: f64) -> EgoVelocityNoise {
        let learnt = &self.noise_level;
        let kappa = learnt.direction_scale();
        let working_kappa = kappa.max(1.0);
        EgoVelocityNoise {
            doppler_sigma: learnt.doppler_variance().sqrt().max(self.config.radar.doppler_sigma_m_s),
            point_noise: self.config.radar.point_noise().with_angles_scaled(working_kappa.sqrt()),
            direction_scale: kappa / working_kappa,
            unmodelled_attenuation: learnt.unmodelled_direction_share(),
            kept_variance,
        }
    }

    /// The Doppler update of the static points `inliers` (of `candidates` points) in the
    /// configured form.
    fn update(
        &mut self,
        ctx: &mut StageContext,
        inliers: &[RadarPoint],
        candidates: usize,
        noise: &EgoVelocityNoise,
        report: &mut StageReport,
    ) -> Result<()> {
        match self.config.model {
            DopplerModel::PerPoint => {
                let (gyro, sigma) = (ctx.imu_smoothed.gyro, self.config.radar.doppler_sigma_m_s);
                let mut model = DopplerVelocity::new(&ctx.blocks.imu, ctx.blocks.extrinsics, gyro, inliers, sigma)?
                    .gated(self.config.gate_probability)?;
                model.point_noise = Some(self.config.radar.point_noise());
                report.updates = counts(&ctx.filter.update(&model)?);
                Ok(())
            }
            DopplerModel::BiasCompensated | DopplerModel::DirectionCalibrated => {
                self.compensated_update(ctx, inliers, candidates, noise, report)
            }
        }
    }

    /// The bias-compensated Doppler update (models::EgoVelocity), then the scan's
    /// residuals into the noise level, then the reset rule of `updates.doppler_reset_after_scans`.
    fn compensated_update(
        &mut self,
        ctx: &mut StageContext,
        inliers: &[RadarPoint],
        candidates: usize,
        noise: &EgoVelocityNoise,
        report: &mut StageReport,
    ) -> Result<()> {
        let (blocks, state, gyro) = (ctx.blocks, ctx.filter.state(), ctx.imu_smoothed.gyro);
        let calibrated = self.direction_calibrated(ctx.imu_sample.t);
        report.set("direction_calibrated", if calibrated { 1.0 } else { 0.0 });
        let fitted = match calibrated {
            true => self.calibrated_model(ctx, inliers, noise),
            false => EgoVelocity::from_points_with(state, &blocks.imu, blocks.extrinsics, gyro, inliers, noise)
                .map(|m| (m.measured, m)),
        };
        let (plain_fit, mut model) = match fitted {
            Ok((fit, m)) => (fit, m.gated(self.config.gate_probability)?),
            Err(e) => {
                report.warnings.push(EstimatorWarning::NoDopplerUpdate { error: e });
                return Ok(());
            }
        };
        model.time_offset = time_shift(ctx)?;
        // A calibration far off makes the Jacobian as uncertain as the velocity it is built
        // from; a known one adds nothing (models::second_order).
        let second_order = model.second_order_noise(ctx.filter)?;
        model.covariance += second_order;
        // Every static scene teaches the noise level, whether or not the filter agrees with
        // it: learning only from accepted scans would keep the scans whose attenuation the
        // current level under-models out.
        self.learn_noise(ctx, inliers, &model, &plain_fit, noise.kept_variance)?;
        let update = ctx.filter.update(&model)?;
        report.set("doppler_nis", update.groups.first().map_or(0.0, |g| g.statistic));
        let mut whole = counts(&update);
        // Only a scan most of whose points agree on one velocity counts against the filter:
        // a scan of clutter is rejected on its own merits.
        let credible = inliers.len() >= CREDIBLE_MIN_INLIERS
            && inliers.len() as f64 >= CREDIBLE_MIN_INLIER_SHARE * candidates as f64;
        if whole.accepted > 0 {
            self.rejected_in_a_row = 0;
        } else if credible {
            self.rejected_in_a_row += 1;
        }
        if self.config.reset_after > 0 && self.rejected_in_a_row >= self.config.reset_after {
            whole = self.reset_velocity(ctx, &model, report)?;
        }
        report.updates =
            UpdateCounts { accepted: whole.accepted * inliers.len(), rejected: whole.rejected * inliers.len() };
        Ok(())
    }

    /// Whether this scan's measurement is the direction-calibrated one: configured so, or
    /// the learnt angular noise has been beyond what the bias-compensated model's
    /// first-order attenuation holds (docs/rio-models.md, "Beyond the first order").
    fn direction_calibrated(&mut self, now: eskf::Time) -> bool {
        let learnt = self.noise_level.learnt_direction_scale();
        let above = learnt > HAND_OVER_ABOVE * MAX_DIRECTION_SCALE;
        self.above_since = if above { self.above_since.or(Some(now)) } else { None };
        self.beyond_first_order = match self.beyond_first_order {
            true => learnt >= MAX_DIRECTION_SCALE,
            false => self.above_since.is_some_and(|since| now.seconds_since(since) >= HAND_OVER_AFTER_S),
        };
        self.config.model == DopplerModel::DirectionCalibrated || self.beyond_first_order
    }

    /// The direction-calibrated measurement (docs/rio-models.md, "Direction-calibrated
    /// Doppler update") and the plain least-squares fit of the measured directions (for the
    /// noise level's excess test). The posterior directions use the angular noise as learnt;
    /// what that noise adds beyond the attenuated model's cap is uncertain (timing errors
    /// read as direction noise), so the difference it makes to the fit is carried as noise.
    fn calibrated_model(
        &mut self,
        ctx: &StageContext,
        inliers: &[RadarPoint],
        noise: &EgoVelocityNoise,
    ) -> Result<(Vector3<f64>, EgoVelocity)> {
        let (blocks, state, gyro) = (ctx.blocks, ctx.filter.state(), ctx.imu_smoothed.gyro);
        let plain_noise = EgoVelocityNoise { direction_scale: 0.0, unmodelled_attenuation: 0.0, ..*noise };
        let plain = EgoVelocity::from_points_with(state, &blocks.imu, blocks.extrinsics, gyro, inliers, &plain_noise)?;
        let (learnt, capped) = (self.noise_level.learnt_direction_scale(), self.noise_level.direction_scale());
        let (PointNoise::Spherical(_), Some(sigmas)) = (noise.point_noise, self.angle_sigmas(learnt)) else {
            return Ok((plain.measured, plain));
        };
        self.directions.refresh(&sigmas);
        let Some(mut rows) = self.calibrated_rows(inliers, noise, &sigmas) else { return Ok((plain.measured, plain)) };
        let mut model = EgoVelocity::from_rows(state, &blocks.imu, blocks.extrinsics, gyro, &rows, &plain_noise)?;
        if let Some(at_cap) = self.angle_sigmas(capped).filter(|_| learnt > capped) {
            if self.redirect_rows(&mut rows, inliers, &at_cap).is_some() {
                let fit = EgoVelocity::from_rows(state, &blocks.imu, blocks.extrinsics, gyro, &rows, &plain_noise)?;
                let beyond = model.measured - fit.measured;
                model.covariance += beyond * beyond.transpose();
            }
        }
        Ok((plain.measured, model))
    }

    /// The configured angular sigmas with `kappa` times their variance (None without
    /// spherical point noise).
    fn angle_sigmas(&self, kappa: f64) -> Option<SphericalSigmas> {
        match self.config.radar.point_noise().with_angles_scaled(kappa.sqrt()) {
            PointNoise::Spherical(sigmas) => Some(sigmas),
            PointNoise::Isotropic { .. } => None,
        }
    }

    /// The Doppler rows with each point's expected true direction (doppler::direction_prior)
    /// at the angular noise `sigmas`, weighted by the working noise's direction covariance.
    fn calibrated_rows(
        &self,
        inliers: &[RadarPoint],
        noise: &EgoVelocityNoise,
        sigmas: &SphericalSigmas,
    ) -> Option<Vec<DopplerRow>> {
        let rows = inliers.iter().map(|p| {
            let direction = self.directions.estimate(&p.position, sigmas)?;
            let covariance = direction_covariance(&p.position, &noise.point_noise).ok()?;
            Some(DopplerRow { direction, covariance, doppler: p.doppler })
        });
        rows.collect()
    }

    /// The same rows with the expected directions at the angular noise `sigmas`.
    fn redirect_rows(&self, rows: &mut [DopplerRow], inliers: &[RadarPoint], sigmas: &SphericalSigmas) -> Option<()> {
        for (row, p) in rows.iter_mut().zip(inliers) {
            row.direction = self.directions.estimate(&p.position, sigmas)?;
        }
        Some(())
    }

    /// The velocity changed in a way the IMU model missed: widen its covariance by the
    /// innovation (`RESET_WIDENING` times its size, in every direction) and take the scan.
    fn reset_velocity(
        &mut self,
        ctx: &mut StageContext,
        model: &EgoVelocity,
        report: &mut StageReport,
    ) -> Result<UpdateCounts> {
        let residual = eskf::MeasurementModel::linearize(model, ctx.filter.state())?.residual;
        let size = residual.iter().map(|r| r * r).sum::<f64>().sqrt();
        let widen = nalgebra::DMatrix::<f64>::identity(3, 3) * (RESET_WIDENING * size).powi(2);
        ctx.filter.add_noise(ctx.blocks.imu.velocity, &widen)?;
        let whole = counts(&ctx.filter.update(model)?);
        report.warnings.push(EstimatorWarning::VelocityReset {
            rejected_in_a_row: self.rejected_in_a_row,
            widened_m_s: RESET_WIDENING * size,
            taken: whole.accepted > 0,
        });
        self.rejected_in_a_row = 0;
        Ok(whole)
    }

    /// Adds the scan's residuals about the filter's predicted radar velocity to the noise
    /// level (doppler::noise_level), the direction terms at the configured angular noise.
    fn learn_noise(
        &mut self,
        ctx: &mut StageContext,
        inliers: &[RadarPoint],
        model: &EgoVelocity,
        plain_fit: &Vector3<f64>,
        kept_variance: f64,
    ) -> Result<()> {
        let (v, covariance) = model.predicted(ctx.filter)?;
        let configured = self.config.radar.point_noise();
        if let Some(scan) = ScanResiduals::about_prediction(inliers, &v, &covariance, &configured, kept_variance) {
            if scan.excess_over_fit(inliers, plain_fit, kept_variance) <= MAX_PREDICTION_EXCESS {
                self.noise_level.observe(&scan);
            }
        }
        Ok(())
    }
}

/// How the radar velocity moves with the time offset at this scan (models::TimeShift):
/// `dv_R/dt = R_IRᵀ (f − b_a + R_WIᵀ g − ω × R_WIᵀ v)`, the body-frame acceleration of
/// the IMU seen in the radar frame (the lever arm's `ω̇ × t_IR` is left out: the gyro
/// does not measure `ω̇`), from the IMU's means over windows centred on the scan
/// (StageContext::imu_smoothed: one sample's noise there is errors in the variables).
fn time_shift(ctx: &StageContext) -> Result<Option<TimeShift>> {
    let Some(block) = ctx.blocks.time_offset else { return Ok(None) };
    let state = ctx.filter.state();
    let imu = ctx.blocks.imu.read(state)?;
    let rotation = ctx.blocks.extrinsics.read(state)?.rotation;
    let (sample, omega) = (&ctx.imu_smoothed, ctx.imu_smoothed.gyro - imu.b_g);
    let body_velocity = imu.q.inverse_transform_vector(&imu.v);
    let body_acceleration =
        sample.accel - imu.b_a + imu.q.inverse_transform_vector(&GRAVITY) - omega.cross(&body_velocity);
    let rate = rotation.inverse_transform_vector(&body_acceleration);
    Ok(Some(TimeShift { block, processed_at: *state.get(block)?, rate }))
}
