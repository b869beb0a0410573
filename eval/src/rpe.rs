//! Relative pose error per distance travelled.
//!
//! Segments are chosen on the ground truth's path as evo does for `--delta D --delta_unit m
//! --pairs_from_reference` (consecutive, non-overlapping): starting at the first matched pose,
//! the segment ends at the first pose whose accumulated path since the start reaches `D`, and
//! the next segment starts there. For a segment (i, j) the error is
//! `E = (Q_i⁻¹ Q_j)⁻¹ (P_i⁻¹ P_j)` (Q truth, P estimate); its translation norm and rotation
//! angle are reported as RMSE (evo's numbers) and normalised by the segment's true path length
//! (KITTI-style % and deg/m). RPE is invariant to a global alignment, so none is applied.

use eskf::so3;
use nalgebra::Isometry3;
use serde::Serialize;

/// RPE statistics for one segment length.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RpeStats {
    /// Requested segment length, m.
    pub delta_m: f64,
    pub segments: usize,
    /// Mean of 100·|t_err| / segment length, %.
    pub translation_percent: f64,
    /// Mean of angle_err / segment length, deg/m.
    pub rotation_deg_per_m: f64,
    /// RMS of |t_err|, m (evo_rpe's `rmse` for `trans_part`).
    pub translation_rmse_m: f64,
    /// RMS of angle_err, deg (evo_rpe's `rmse` for `angle_deg`).
    pub rotation_rmse_deg: f64,
}

/// Consecutive index pairs whose true path length reaches `delta` (evo's scheme).
pub fn segments_by_path(truth: &[Isometry3<f64>], delta: f64) -> Vec<(usize, usize, f64)> {
    let mut out = Vec::new();
    let (mut start, mut path) = (0, 0.0);
    for i in 1..truth.len() {
        path += (truth[i].translation.vector - truth[i - 1].translation.vector).norm();
        if path >= delta {
            out.push((start, i, path));
            start = i;
            path = 0.0;
        }
    }
    out
}

/// RPE for one segment length; `None` if the trajectory is shorter than `delta`.
pub fn rpe(truth: &[Isometry3<f64>], estimate: &[Isometry3<f64>], delta: f64) -> Option<RpeStats> {
    if truth.len() != estimate.len() {
        return None;
    }
    let segs = segments_by_path(truth, delta);
    if segs.is_empty() {
        return None;
    }
    let (mut pct, mut dpm, mut t2, mut r2) = (0.0, 0.0, 0.0, 0.0);
    for &(i, j, len) in &segs {
        let dq = truth[i].inverse() * truth[j];
        let dp = estimate[i].inverse() * estimate[j];
        let e = dq.inverse() * dp;
        let (t, r) = (e.translation.vector.norm(), so3::log(&e.rotation).norm().to_degrees());
        pct += 100.0 * t / len;
        dpm += r / len;
        t2 += t * t;
        r2 += r * r;
    }
    let n = segs.len() as f64;
    Some(RpeStats {
        delta_m: delta,
        segments: segs.len(),
        translation_percent: pct / n,
        rotation_deg_per_m: dpm / n,
        translation_rmse_m: (t2 / n).sqrt(),
        rotation_rmse_deg: (r2 / n).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn line(n: usize, step: f64) -> Vec<Isometry3<f64>> {
        (0..n).map(|i| Isometry3::translation(i as f64 * step, 0.0, 0.0)).collect()
    }

    #[test]
    fn segments_follow_the_true_path() {
        let s = segments_by_path(&line(11, 0.25), 1.0);
        assert_eq!(s.iter().map(|s| (s.0, s.1)).collect::<Vec<_>>(), vec![(0, 4), (4, 8)]);
    }

    #[test]
    fn a_scale_error_gives_its_percentage_and_a_global_offset_none() {
        let truth = line(21, 0.5);
        let est: Vec<_> = truth.iter().map(|p| Isometry3::translation(p.translation.x * 1.02, 0.0, 0.0)).collect();
        let r = rpe(&truth, &est, 2.0).unwrap();
        assert_eq!(r.segments, 5);
        assert!((r.translation_percent - 2.0).abs() < 1e-9 && r.rotation_deg_per_m.abs() < 1e-12);
        let moved = Isometry3::new(Vector3::new(3.0, 1.0, 0.0), Vector3::new(0.0, 0.2, 1.0));
        let shifted: Vec<_> = truth.iter().map(|p| moved * p).collect();
        let r = rpe(&truth, &shifted, 2.0).unwrap();
        assert!(r.translation_rmse_m < 1e-12 && r.rotation_rmse_deg < 1e-5);
        assert!(rpe(&truth, &est, 100.0).is_none());
    }
}
