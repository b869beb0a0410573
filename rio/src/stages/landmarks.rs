//! The landmark stage: persistent landmarks predicted into the current radar frame
//! (eq. 6), associated with the scan's detections, updated with their ranges (eq. 4);
//! long trails promoted into the pool, landmarks that prove ambiguous retired
//! (docs/rio.md, "One scan", steps 4-6).

use super::{counts, detection_uncertainty, Matching};
use crate::config::{LandmarkConfig, RioConfig};
use crate::estimator::{ScanData, ScanStage, StageContext, StageReport};
use crate::matching::associate::{associate, Association, UncertainPoint};
use crate::models::{initialize_landmark, LandmarkDistance, LandmarkObservation, PointNoise};
use eskf::{BlockId, LandmarkPool, Result};
use nalgebra::Vector3;
use std::collections::VecDeque;

/// Bookkeeping of one persistent landmark.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LandmarkTrack {
    /// Index of the scan it was last matched in.
    pub last_seen: u64,
    pub hits: usize,
    /// The association costs (squared Mahalanobis distances) of its latest matches, oldest
    /// first, at most `[landmarks] consistency_window` of them.
    pub recent_costs: VecDeque<f64>,
}

impl LandmarkTrack {
    /// Records the cost of a match; true if the latest `window` costs sum beyond `limit`
    /// (the landmark is being matched with something that is not its scatterer).
    fn matched(&mut self, scan: u64, cost: f64, window: usize, limit: f64) -> bool {
        self.last_seen = scan;
        self.hits += 1;
        if window == 0 {
            return false;
        }
        self.recent_costs.push_back(cost);
        while self.recent_costs.len() > window {
            self.recent_costs.pop_front();
        }
        self.recent_costs.len() == window && self.recent_costs.iter().sum::<f64>() > limit
    }
}

/// What the landmark stage is configured with (sections of [`RioConfig`]).
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkStageConfig {
    /// `[updates] landmarks`.
    pub enabled: bool,
    pub landmarks: LandmarkConfig,
    pub matching: Matching,
    /// `[trails] promote_after`.
    pub promote_after: usize,
    /// `[gating] landmark`.
    pub gate_probability: f64,
    /// `[radar] range_sigma`, m.
    pub range_sigma: f64,
    pub point_noise: PointNoise,
}

impl LandmarkStageConfig {
    pub fn from_config(config: &RioConfig) -> Self {
        LandmarkStageConfig {
            enabled: config.updates.landmarks,
            landmarks: config.landmarks.clone(),
            matching: Matching::from_config(config),
            promote_after: config.trails.promote_after,
            gate_probability: config.gating.landmark,
            range_sigma: config.radar.range_sigma_m,
            point_noise: config.radar.point_noise(),
        }
    }
}

/// The landmark stage and its pool.
#[derive(Clone)]
pub struct LandmarkStage {
    config: LandmarkStageConfig,
    pool: LandmarkPool<LandmarkTrack>,
}

impl LandmarkStage {
    pub fn new(config: LandmarkStageConfig) -> Self {
        let pool = LandmarkPool::new("landmark", config.landmarks.capacity);
        LandmarkStage { config, pool }
    }

    pub fn pool(&self) -> &LandmarkPool<LandmarkTrack> {
        &self.pool
    }
}

impl ScanStage for LandmarkStage {
    fn name(&self) -> &'static str {
        "landmark"
    }

    fn skippable(&self) -> bool {
        true
    }

    fn process(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        for key in ["retired_crowded", "retired_inconsistent"] {
            report.set(key, 0.0);
        }
        if !self.config.enabled || self.pool.is_empty() {
            return Ok(());
        }
        let ids = self.pool.ids();
        let predictions = ids.iter().map(|id| self.predict(ctx, *id)).collect::<Result<Vec<_>>>()?;
        let detections = detection_uncertainty(scan.detections(), &self.config.point_noise)?;
        let m = &self.config.matching;
        let found = associate(&predictions, &detections, m.gate, m.ambiguity_margin);
        let (pairs, retire) = self.screen(&ids, &found, ctx.scan_index);
        for &(_, d) in &pairs {
            scan.taken[d] = true;
        }
        let observations: Vec<LandmarkObservation> = pairs
            .iter()
            .map(|&(l, d)| LandmarkObservation { landmark: ids[l], range: scan.detections()[d].position.norm() })
            .collect();
        if !observations.is_empty() {
            let pose = ctx.scan_pose()?;
            let model = LandmarkDistance::new(pose, ctx.blocks.extrinsics, observations, self.config.range_sigma)?
                .gated(self.config.gate_probability)?;
            report.updates = counts(&ctx.filter.update(&model)?);
        }
        self.retire(ctx, &ids, &retire, report)
    }

    fn finish(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        let promoted = if self.config.enabled && calibrated(ctx, &self.config.landmarks) {
            self.promote(ctx, std::mem::take(&mut scan.promotable))?
        } else {
            0
        };
        let mut retired = report.value("retired_crowded").unwrap_or(0.0) as usize
            + report.value("retired_inconsistent").unwrap_or(0.0) as usize;
        if let (Some(max_unseen), false) = (self.config.landmarks.max_unseen_scans, report.skipped) {
            let now = ctx.scan_index;
            retired += self.pool.retain(ctx.filter, |_, t| now - t.last_seen <= max_unseen)?;
        }
        report.set("landmarks", self.pool.len() as f64);
        report.set("promoted", promoted as f64);
        report.set("retired", retired as f64);
        Ok(())
    }
}

/// Whether the extrinsics are certain enough to place landmarks (`[landmarks]
/// max_calibration_sigma_*`; fixed extrinsics are).
fn calibrated(ctx: &StageContext, config: &LandmarkConfig) -> bool {
    let sigmas = |id| ctx.filter.sigmas(id).ok().map(|s: Vec<f64>| s.iter().fold(0.0_f64, |a, b| a.max(*b)));
    let (t, r) = (sigmas(ctx.blocks.extrinsics.translation.any()), sigmas(ctx.blocks.extrinsics.rotation.any()));
    t.is_none_or(|t| t <= config.max_calibration_sigma_m)
        && r.is_none_or(|r| r <= config.max_calibration_sigma_deg.to_radians())
}

impl LandmarkStage {
    /// A landmark predicted into the current radar frame (eq. 6), with the covariance of
    /// that prediction over the pose, the landmark and the extrinsics (cross terms
    /// included) plus the prediction σ. After a lap the pose has drifted since the
    /// landmark was initialised; its own covariance alone would make the gate too tight.
    fn predict(&self, ctx: &mut StageContext, id: BlockId<Vector3<f64>>) -> Result<UncertainPoint> {
        let geometry = ctx.scan_geometry()?;
        let predicted = geometry.landmark(ctx.filter.state(), id)?;
        let covariance = geometry.covariance(ctx.filter, &predicted)? + self.config.matching.prediction_covariance;
        Ok(UncertainPoint { point: predicted.point, covariance })
    }

    /// The matches to update with, and per landmark whether to retire it (crowded, or
    /// failing the sequential test of docs/rio.md, "Matching": the latest costs of a
    /// landmark matched with its own scatterer sum to a χ²(3 window) variable).
    fn screen(
        &mut self,
        ids: &[BlockId<Vector3<f64>>],
        found: &Association,
        scan: u64,
    ) -> (Vec<(usize, usize)>, Vec<Retire>) {
        let config = &self.config.landmarks;
        let crowded = |l: usize| config.retire_crowded && found.crowded[l];
        let window = config.consistency_window;
        let limit = eskf::chi2::quantile_cached(config.consistency_probability, 3 * window.max(1));
        let mut retire: Vec<Retire> =
            (0..ids.len()).map(|l| if crowded(l) { Retire::Crowded } else { Retire::No }).collect();
        for (&(l, _), &cost) in found.pairs.iter().zip(&found.costs).filter(|((l, _), _)| !crowded(*l)) {
            let track = self.pool.payload_mut(ids[l]);
            if track.is_some_and(|t| t.matched(scan, cost, window, limit)) {
                retire[l] = Retire::Inconsistent;
            }
        }
        // A retired landmark's detection is left to the trails, as any unmatched one.
        let pairs = found.pairs.iter().copied().filter(|&(l, _)| retire[l] == Retire::No).collect();
        (pairs, retire)
    }

    fn retire(
        &mut self,
        ctx: &mut StageContext,
        ids: &[BlockId<Vector3<f64>>],
        retire: &[Retire],
        report: &mut StageReport,
    ) -> Result<()> {
        let (mut crowded, mut inconsistent) = (0, 0);
        for (id, why) in ids.iter().zip(retire) {
            match why {
                Retire::No => continue,
                Retire::Crowded => crowded += 1,
                Retire::Inconsistent => inconsistent += 1,
            }
            self.pool.remove(ctx.filter, *id)?;
        }
        report.set("retired_crowded", crowded as f64);
        report.set("retired_inconsistent", inconsistent as f64);
        Ok(())
    }

    /// Promotes `trails` into the pool, from their newest detection (this scan's). A full
    /// pool evicts its least recently seen landmark if that was not seen in this scan;
    /// otherwise the trail is dropped.
    fn promote(&mut self, ctx: &mut StageContext, trails: Vec<crate::trails::Trail>) -> Result<usize> {
        let mut promoted = 0;
        for trail in trails {
            if self.pool.capacity() == 0 {
                break;
            }
            if self.pool.is_full() {
                let oldest = self.pool.iter().min_by_key(|(_, t)| t.last_seen).map(|(id, t)| (id, t.last_seen));
                match oldest {
                    Some((id, seen)) if seen < ctx.scan_index => {
                        self.pool.remove(ctx.filter, id)?;
                    }
                    _ => continue,
                }
            }
            let current = ctx.scan_pose()?;
            let (state, extrinsics) = (ctx.filter.state(), &ctx.blocks.extrinsics);
            let init =
                initialize_landmark(state, &current, extrinsics, &trail.newest().point, &self.config.point_noise)?;
            let track = LandmarkTrack { last_seen: ctx.scan_index, ..LandmarkTrack::default() };
            init.insert(&mut self.pool, ctx.filter, track)?;
            promoted += 1;
        }
        Ok(promoted)
    }
}

/// Why a landmark leaves the pool after this scan's association.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Retire {
    No,
    Crowded,
    Inconsistent,
}

#[cfg(test)]
mod tests {
    use super::LandmarkTrack;

    #[test]
    fn a_landmark_is_inconsistent_only_when_its_latest_costs_add_up_beyond_the_limit() {
        let limit = eskf::chi2::quantile(0.99, 15);
        let mut own = LandmarkTrack::default();
        // Costs of a landmark matched with its own scatterer average 3 (χ²(3)).
        for k in 0..20u64 {
            assert!(!own.matched(k, [1.0, 5.0, 3.0, 2.0, 4.0][k as usize % 5], 5, limit));
        }
        assert_eq!((own.hits, own.last_seen, own.recent_costs.len()), (20, 19, 5));
        // Matched with a neighbour: each cost alone passes the 3-DOF gate (11.3), five in a row do not.
        let mut neighbour = LandmarkTrack::default();
        let verdicts: Vec<bool> = (0..5).map(|k| neighbour.matched(k, 8.0, 5, limit)).collect();
        assert_eq!(verdicts, [false, false, false, false, true]);
        // Window 0: the test is off.
        let mut off = LandmarkTrack::default();
        assert!((0..10).all(|k| !off.matched(k, 100.0, 0, limit)));
        assert!(off.recent_costs.is_empty());
    }
}
