//! The trail stage: each trail's newest point predicted through its clone into the
//! current radar frame (eq. 5), associated with the detections no landmark took, updated
//! with their ranges (eq. 3); then trails grow, end and start (crate::trails), and long
//! ones are offered to the landmark stage (docs/rio.md, "One scan", steps 4-6).

use super::{counts, detection_uncertainty, Matching};
use crate::config::RioConfig;
use crate::estimator::{ScanData, ScanStage, StageContext, StageReport};
use crate::matching::associate::{associate, UncertainPoint};
use crate::models::{PointNoise, PoseBlocks, TrailDistance, TrailObservation};
use crate::trails::Trails;
use eskf::Result;

/// What the trail stage is configured with (sections of [`RioConfig`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TrailStageConfig {
    /// `[updates] trails`: update the filter (the trails are tracked either way, so that
    /// landmarks can still be promoted).
    pub update: bool,
    pub matching: Matching,
    /// `[trails] promote_after`.
    pub promote_after: usize,
    /// `[gating] trail`.
    pub gate_probability: f64,
    /// `[radar] range_sigma`, m.
    pub range_sigma: f64,
    pub point_noise: PointNoise,
}

impl TrailStageConfig {
    pub fn from_config(config: &RioConfig) -> Self {
        TrailStageConfig {
            update: config.updates.trails,
            matching: Matching::from_config(config),
            promote_after: config.trails.promote_after,
            gate_probability: config.gating.trail,
            range_sigma: config.radar.range_sigma_m,
            point_noise: config.radar.point_noise(),
        }
    }
}

/// The trail stage and its trails.
#[derive(Clone)]
pub struct TrailStage {
    config: TrailStageConfig,
    trails: Trails,
}

impl TrailStage {
    pub fn new(config: TrailStageConfig) -> Self {
        TrailStage { config, trails: Trails::default() }
    }

    pub fn trails(&self) -> &Trails {
        &self.trails
    }
}

impl ScanStage for TrailStage {
    fn name(&self) -> &'static str {
        "trail"
    }

    fn skippable(&self) -> bool {
        true
    }

    fn process(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        let free: Vec<usize> = (0..scan.detections().len()).filter(|&i| !scan.is_taken(i)).collect();
        let (predictions, predicted_trails) = self.predict(ctx)?;
        let free_points: Vec<_> = free.iter().map(|&i| scan.detections()[i]).collect();
        let free_uncertain = detection_uncertainty(&free_points, &self.config.point_noise)?;
        let m = &self.config.matching;
        let pairs = associate(&predictions, &free_uncertain, m.gate, m.ambiguity_margin).pairs;
        let mut observations = Vec::new();
        let mut matches = Vec::with_capacity(pairs.len());
        let mut matched = vec![false; free.len()];
        for &(p, f) in &pairs {
            let detection = free_points[f].position;
            for past in &self.trails.get(predicted_trails[p]).points {
                if let Some(clone) = ctx.clones.by_seq(past.clone_seq) {
                    observations.push(TrailObservation::new(clone, past.point, detection.norm())?.of_detection(f));
                }
            }
            matches.push((predicted_trails[p], detection));
            matched[f] = true;
        }
        if self.config.update && !observations.is_empty() {
            let (pose, noise) = (ctx.scan_pose()?, self.config.point_noise);
            let ext = ctx.blocks.extrinsics;
            let model = TrailDistance::new(pose, ext, observations, self.config.range_sigma, noise)?
                .gated(self.config.gate_probability)?;
            report.updates = counts(&ctx.filter.update(&model)?);
        }
        let unmatched = free_points.iter().zip(&matched).filter(|(_, m)| !**m).map(|(p, _)| p.position);
        let oldest_live = ctx.clones.oldest().map(|c| c.seq).unwrap_or(scan.clone_seq);
        self.trails.advance(&matches, unmatched, scan.clone_seq, oldest_live);
        scan.promotable = self.trails.take_promotable(self.config.promote_after.max(1));
        Ok(())
    }

    /// The trails the landmark stage did not take go back to the trails.
    fn finish(&mut self, _ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        self.trails.restore(std::mem::take(&mut scan.promotable));
        report.set("active_trails", self.trails.len() as f64);
        Ok(())
    }
}

impl TrailStage {
    /// Each trail's newest point predicted into the current radar frame through its clone
    /// (eq. 5), with the past point's noise rotated along and the prediction σ; and the
    /// index of the trail of each prediction (a trail whose clone left has none).
    fn predict(&self, ctx: &StageContext) -> Result<(Vec<UncertainPoint>, Vec<usize>)> {
        let geometry = ctx.scan_geometry()?;
        let mut predictions = Vec::new();
        let mut predicted_trails = Vec::new();
        for (index, trail) in self.trails.iter().enumerate() {
            let newest = trail.newest();
            let Some(clone) = ctx.clones.by_seq(newest.clone_seq) else { continue };
            let predicted = geometry.past_point(ctx.filter.state(), &PoseBlocks::of_clone(clone)?, &newest.point)?;
            let rotation = predicted.past_point_jacobian.unwrap_or_else(nalgebra::Matrix3::identity);
            let covariance = rotation * self.config.point_noise.covariance(&newest.point)? * rotation.transpose()
                + self.config.matching.prediction_covariance;
            predictions.push(UncertainPoint { point: predicted.point, covariance });
            predicted_trails.push(index);
        }
        Ok((predictions, predicted_trails))
    }
}
