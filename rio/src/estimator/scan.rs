//! The per-scan pipeline of the estimator.

use super::doppler::counts;
use super::{LandmarkTrack, RioEstimator, ScanReport};
use crate::matching::associate::{associate, UncertainPoint};
use crate::models::{
    initialize_landmark, LandmarkDistance, LandmarkObservation, PoseBlocks, TrailDistance, TrailObservation,
};
use crate::preprocess::filter_points;
use eskf::Result;
use nalgebra::{Matrix3, Vector3};
use sensors::{RadarPoint, RadarScan};
use std::time::Instant;

impl RioEstimator {
    /// Runs one scan at the state's current time (the caller propagated to it).
    pub(super) fn process_scan(&mut self, scan: &RadarScan) -> Result<ScanReport> {
        let started = Instant::now();
        self.scan_index += 1;
        let mut report = ScanReport { t: scan.t, points_in: scan.points.len(), ..ScanReport::default() };
        let cfg = self.config.clone();

        let filtered = filter_points(&scan.points, &cfg.preprocess);
        report.preprocess = filtered.counts;
        if filtered.counts.non_finite > 0 {
            report.warnings.push(format!("{} non-finite points dropped", filtered.counts.non_finite));
        }
        let clone_seq = self.clones.push(&mut self.filter, scan.t)?.seq;
        let mut lap = Instant::now();
        let mut stage = |slot: &mut f64| {
            *slot = lap.elapsed().as_secs_f64();
            lap = Instant::now();
        };
        let mut stages =
            crate::estimator::StageTimes { preprocess: started.elapsed().as_secs_f64(), ..Default::default() };

        // Doppler: unwrap, RANSAC, the static points at the scan's noise level, update.
        let (points, static_points) = self.doppler_stage(&filtered.points, &cfg, &mut report)?;

        stage(&mut stages.doppler);

        // Detections for matching: the static points when RANSAC found them, else all.
        let detections: Vec<RadarPoint> = static_points.unwrap_or(points);
        let noise = cfg.radar.point_noise();
        let uncertain: Vec<UncertainPoint> = detections
            .iter()
            .map(|d| Ok(UncertainPoint { point: d.position, covariance: noise.covariance(&d.position)? }))
            .collect::<Result<_>>()?;
        let mut taken = vec![false; detections.len()];
        let gate = eskf::chi2::quantile_cached(cfg.trails.gate_probability, 3);
        let prediction_cov = Matrix3::identity() * cfg.trails.prediction_sigma.powi(2);
        let current = PoseBlocks::of_imu(&self.imu);

        // The processing budget (docs/flight-stack.md): past it, skip what costs most per
        // unit of information first, the trails, then the landmarks; both are frozen, not lost.
        let budget = cfg.online.scan_budget_ms.map(|ms| ms * 1e-3);
        let over = |predicted: f64| budget.is_some_and(|b| started.elapsed().as_secs_f64() + predicted > b);
        report.budget.landmarks_skipped = over(0.0);

        // Landmarks: predict (eq. 6), associate, update.
        if cfg.updates.landmarks && !report.budget.landmarks_skipped && !self.landmarks.is_empty() {
            let ids = self.landmarks.ids();
            let mut predictions = Vec::with_capacity(ids.len());
            for id in &ids {
                let (point, covariance) = self.landmark_prediction(*id)?;
                predictions.push(UncertainPoint { point, covariance: covariance + prediction_cov });
            }
            let found = associate(&predictions, &uncertain, gate, cfg.trails.ambiguity_margin);
            let crowded = |l: usize| cfg.landmarks.retire_crowded && found.crowded[l];
            // The sequential test of docs/rio.md ("Matching"): the latest costs of a landmark
            // matched with its own scatterer sum to a χ²(3 window) variable.
            let window = cfg.landmarks.consistency_window;
            let limit = eskf::chi2::quantile_cached(cfg.gating.landmark, 3 * window.max(1));
            let mut inconsistent = vec![false; ids.len()];
            for (&(l, _), &cost) in found.pairs.iter().zip(&found.costs).filter(|((l, _), _)| !crowded(*l)) {
                if let Some(track) = self.landmarks.payload_mut(ids[l]) {
                    inconsistent[l] = track.matched(self.scan_index, cost, window, limit);
                }
            }
            // A retired landmark's detection is left to the trails, as any unmatched one.
            let pairs: Vec<(usize, usize)> =
                found.pairs.iter().copied().filter(|&(l, _)| !crowded(l) && !inconsistent[l]).collect();
            for &(_, d) in &pairs {
                taken[d] = true;
            }
            let observations: Vec<LandmarkObservation> = pairs
                .iter()
                .map(|&(l, d)| LandmarkObservation { landmark: ids[l], range: detections[d].position.norm() })
                .collect();
            if !observations.is_empty() {
                let mut model = LandmarkDistance::new(current, self.extrinsics, observations, cfg.radar.range_sigma)?;
                model.probability = cfg.gating.landmark;
                report.landmark = counts(&self.filter.update(&model)?);
            }
            for (l, id) in ids.iter().enumerate() {
                if crowded(l) || inconsistent[l] {
                    self.landmarks.remove(&mut self.filter, *id)?;
                    report.retired += 1;
                    report.retired_crowded += usize::from(crowded(l));
                    report.retired_inconsistent += usize::from(inconsistent[l] && !crowded(l));
                }
            }
        }

        stage(&mut stages.landmarks);

        report.budget.trails_skipped = report.budget.landmarks_skipped || over(self.trail_stage_s);
        if report.budget.trails_skipped {
            return self.finish_scan(report, stages, started, lap);
        }

        // Trails: predict each trail's newest point through its clone (eq. 5), associate
        // the remaining detections, update with the ranges, then grow, end and start trails.
        let free: Vec<usize> = (0..detections.len()).filter(|&i| !taken[i]).collect();
        let oldest_live = self.clones.oldest().map(|c| c.seq).unwrap_or(clone_seq);
        let mut predictions = Vec::new();
        let mut predicted_trails = Vec::new();
        for (index, trail) in self.trails.iter().enumerate() {
            let newest = trail.newest();
            let Some(clone) = self.clones.by_seq(newest.clone_seq) else { continue };
            let (point, rotation) = self.past_point_in_current_frame(&PoseBlocks::of_clone(clone)?, &newest.point)?;
            let covariance = rotation * noise.covariance(&newest.point)? * rotation.transpose() + prediction_cov;
            predictions.push(UncertainPoint { point, covariance });
            predicted_trails.push(index);
        }
        let free_uncertain: Vec<UncertainPoint> = free.iter().map(|&i| uncertain[i]).collect();
        let pairs = associate(&predictions, &free_uncertain, gate, cfg.trails.ambiguity_margin).pairs;
        let mut observations = Vec::new();
        let mut matches = Vec::with_capacity(pairs.len());
        let mut matched_detection = vec![false; free.len()];
        for &(p, f) in &pairs {
            let trail = self.trails.get(predicted_trails[p]);
            let detection = detections[free[f]].position;
            for past in &trail.points {
                if let Some(clone) = self.clones.by_seq(past.clone_seq) {
                    observations.push(TrailObservation::new(clone, past.point, detection.norm())?.of_detection(f));
                }
            }
            matches.push((predicted_trails[p], detection));
            matched_detection[f] = true;
        }
        if cfg.updates.trails && !observations.is_empty() {
            let mut model = TrailDistance::new(current, self.extrinsics, observations, cfg.radar.range_sigma, noise)?;
            model.probability = cfg.gating.trail;
            report.trail = counts(&self.filter.update(&model)?);
        }
        let unmatched = free.iter().zip(&matched_detection).filter(|(_, m)| !**m).map(|(&i, _)| detections[i].position);
        self.trails.advance(&matches, unmatched, clone_seq, oldest_live);

        stage(&mut stages.trails);
        // What the trail stage costs, smoothed, for the budget's look-ahead.
        self.trail_stage_s = 0.8 * self.trail_stage_s + 0.2 * stages.trails;

        let calibrated = self.extrinsics_sigmas().is_none_or(|(t, r)| {
            t.amax() <= cfg.landmarks.max_calibration_sigma_m
                && r.amax() <= cfg.landmarks.max_calibration_sigma_deg.to_radians()
        });
        if cfg.updates.landmarks && calibrated {
            report.promoted = self.promote_trails(cfg.trails.promote_after, &noise)?;
        }
        if let Some(max_unseen) = cfg.landmarks.max_unseen_scans {
            let now = self.scan_index;
            report.retired += self.landmarks.retain(&mut self.filter, |_, t| now - t.last_seen <= max_unseen)?;
        }
        self.finish_scan(report, stages, started, lap)
    }

    /// The counts, the health check and the timings that close every scan.
    fn finish_scan(
        &mut self,
        mut report: ScanReport,
        mut stages: crate::estimator::StageTimes,
        started: Instant,
        lap: Instant,
    ) -> Result<ScanReport> {
        report.active_trails = self.trails.len();
        report.landmarks = self.landmarks.len();
        report.clones = self.clones.len();
        (report.learnt_doppler_sigma, report.learnt_angle_scale) = self.learnt_radar_noise();
        report.time_offset_s = self.radar_time_offset();
        self.check_health(&mut report)?;
        stages.bookkeeping = lap.elapsed().as_secs_f64();
        report.stages = stages;
        report.processing_s = started.elapsed().as_secs_f64();
        Ok(report)
    }

    /// Promotes trails detected long enough into the landmark pool, from their newest
    /// detection (this scan's). A full pool evicts its least recently seen landmark if
    /// that was not seen in this scan; otherwise the promotion waits.
    fn promote_trails(&mut self, promote_after: usize, noise: &crate::models::PointNoise) -> Result<usize> {
        let mut promoted = 0;
        for trail in self.trails.take_promotable(promote_after.max(1)) {
            if self.landmarks.capacity() == 0 {
                break;
            }
            if self.landmarks.is_full() {
                let oldest = self.landmarks.iter().min_by_key(|(_, t)| t.last_seen).map(|(id, t)| (id, t.last_seen));
                match oldest {
                    Some((id, seen)) if seen < self.scan_index => {
                        self.landmarks.remove(&mut self.filter, id)?;
                    }
                    _ => continue,
                }
            }
            let current = PoseBlocks::of_imu(&self.imu);
            let init =
                initialize_landmark(self.filter.state(), &current, &self.extrinsics, &trail.newest().point, noise)?;
            init.insert(
                &mut self.landmarks,
                &mut self.filter,
                LandmarkTrack { last_seen: self.scan_index, ..LandmarkTrack::default() },
            )?;
            promoted += 1;
        }
        Ok(promoted)
    }

    /// A landmark predicted into the current radar frame (eq. 6) with the covariance of
    /// that prediction: `J P Jᵀ` over the IMU pose, the landmark and the extrinsics (when
    /// estimated), cross terms included. After a lap the pose has drifted since the
    /// landmark was initialised; its own covariance alone would make the gate too tight.
    fn landmark_prediction(&mut self, id: eskf::BlockId<Vector3<f64>>) -> Result<(Vector3<f64>, Matrix3<f64>)> {
        let s = self.filter.state();
        let world = *s.get(id)?;
        let (p, q) = (*s.get(self.imu.position)?, *s.get(self.imu.orientation)?);
        let ext = self.extrinsics.read(s)?;
        let body = q.inverse() * (world - p); // R_WIᵀ (l − p)
        let point = ext.rotation.inverse() * (body - ext.translation);
        let r_ri = ext.rotation.inverse().to_rotation_matrix().into_inner();
        let rotation = r_ri * q.inverse().to_rotation_matrix().into_inner();
        // ∂p_R/∂δ for δ = [δp, δθ, δl, δt_IR, δR_IR] (right perturbations, docs/rio-models.md).
        let mut blocks = vec![self.imu.position.any(), self.imu.orientation.any(), id.any()];
        let mut jac: Vec<Matrix3<f64>> = vec![-rotation, r_ri * eskf::so3::hat(&body), rotation];
        if self.filter.sigmas(self.extrinsics.translation).is_ok() {
            blocks.extend([self.extrinsics.translation.any(), self.extrinsics.rotation.any()]);
            jac.extend([-r_ri, eskf::so3::hat(&point)]);
        }
        let p_sub = self.filter.covariance_of(&blocks)?;
        let mut cov = Matrix3::zeros();
        for (a, ja) in jac.iter().enumerate() {
            for (b, jb) in jac.iter().enumerate() {
                let block = Matrix3::from_fn(|i, j| p_sub[(3 * a + i, 3 * b + j)]);
                cov += ja * block * jb.transpose();
            }
        }
        Ok((point, 0.5 * (cov + cov.transpose())))
    }

    /// A world point in the current radar frame (eq. 6), and the rotation world → radar.
    fn in_current_radar_frame(&self, world: &Vector3<f64>) -> Result<(Vector3<f64>, Matrix3<f64>)> {
        let s = self.filter.state();
        let (p, q) = (s.get(self.imu.position)?, s.get(self.imu.orientation)?);
        let ext = self.extrinsics.read(s)?;
        let point = ext.rotation.inverse() * (q.inverse() * (world - p) - ext.translation);
        let rotation = (ext.rotation.inverse() * q.inverse()).to_rotation_matrix().into_inner();
        Ok((point, rotation))
    }

    /// A point seen in the radar frame of a past clone, in the current radar frame (eq. 5),
    /// and the rotation from that past radar frame to the current one.
    fn past_point_in_current_frame(
        &self,
        clone: &PoseBlocks,
        past: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, Matrix3<f64>)> {
        let s = self.filter.state();
        let (pc, qc) = (s.get(clone.position)?, s.get(clone.orientation)?);
        let ext = self.extrinsics.read(s)?;
        let world = pc + qc * (ext.translation + ext.rotation * past);
        let (point, world_to_radar) = self.in_current_radar_frame(&world)?;
        let past_to_world = (qc * ext.rotation).to_rotation_matrix().into_inner();
        Ok((point, world_to_radar * past_to_world))
    }

    /// Checks the state and covariance after a scan; a broken covariance is an error.
    fn check_health(&mut self, report: &mut ScanReport) -> Result<()> {
        if !self.filter.state().is_valid() {
            return Err(eskf::FilterError::NonFinite("state after a radar scan".into()));
        }
        let diag = self.filter.covariance().diagonal();
        if let Some(i) = diag.iter().position(|v| !v.is_finite() || *v < 0.0) {
            report.warnings.push(format!("covariance diagonal entry {i} is {}", diag[i]));
            return Err(eskf::FilterError::CovarianceBroken(format!("diagonal entry {i} is {}", diag[i])));
        }
        Ok(())
    }
}
