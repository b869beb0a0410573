//! Trajectory evaluation: the paper's metrics and the field's (evo-compatible) ATE and RPE.
//! Definitions, formulas and the evo comparison: docs/evaluation.md.

pub mod align;
pub mod association;
mod error;
pub mod metrics;
pub mod nees;
mod report;
pub mod rpe;

pub use error::EvalError;
pub use nees::{NeesStats, PoseCovariance};
pub use report::format_table;
pub use rpe::RpeStats;

use nalgebra::{Isometry3, Translation3, Vector3};
use sensors::{Extrinsics, StampedPose};
use serde::Serialize;

/// Timing figures measured by whoever ran the estimator; copied into [`Metrics`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// Each IMU sample's propagation, estimator work alone, µs.
    pub imu_propagation_us: Option<Spread>,
    /// Each radar scan, every stage, estimator work alone, ms.
    pub radar_scan_ms: Option<Spread>,
    /// The flight's duration over the run's wall time (reading and output not included).
    pub realtime_factor: Option<f64>,
}

/// The median and tail of a timing, in the unit its name says.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub p90: f64,
    pub p99: f64,
}

impl Spread {
    /// `median unit median (p90 …, p99 …)`, each with `digits` decimals.
    pub fn describe(&self, unit: &str, digits: usize) -> String {
        format!("{:>8.digits$} {unit} median (p90 {:.digits$}, p99 {:.digits$})", self.median, self.p90, self.p99)
    }
}

/// What to evaluate and how.
#[derive(Clone, Debug, PartialEq)]
pub struct EvalOptions {
    /// Largest |t_gt − t_est| for a match, s (evo's `--t_max_diff`, default 0.01).
    pub max_time_diff_s: f64,
    /// RPE segment lengths, m.
    pub rpe_deltas_m: Vec<f64>,
    /// Two-sided NEES confidence (0.95: bounds [0.2158, 9.3484] for 3 DOF).
    pub nees_confidence: f64,
    /// (estimated, true) extrinsics, when the truth is known.
    pub calibration: Option<(Extrinsics, Extrinsics)>,
    /// The estimated extrinsics' per-axis σ (translation m along the IMU's axes, rotation rad
    /// about the sensor's), for the calibration's NEES.
    pub calibration_sigmas: Option<(Vector3<f64>, Vector3<f64>)>,
    pub timing: Timing,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            max_time_diff_s: 0.01,
            rpe_deltas_m: vec![1.0, 2.0, 5.0],
            nees_confidence: 0.95,
            calibration: None,
            calibration_sigmas: None,
            timing: Timing::default(),
        }
    }
}

/// Every metric of one run. Options are `null` in JSON when the input to compute them is
/// missing (no covariances, no calibration truth, no timing, zero distance).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Matched (truth, estimate) pairs and the poses given.
    pub pairs: usize,
    pub truth_poses: usize,
    pub estimate_poses: usize,
    /// Time spanned by the matched truth poses, s.
    pub duration_s: f64,
    /// Ground-truth path length over the matched poses, m.
    pub distance_m: f64,
    /// Per-axis mean absolute position error (eq. 8), m, and its norm.
    pub mae_x_m: f64,
    pub mae_y_m: f64,
    pub mae_z_m: f64,
    pub mae_norm_m: f64,
    /// Position error at the last matched pose, m, and as % of `distance_m`.
    pub final_error_m: f64,
    pub final_drift_percent: Option<f64>,
    /// ATE RMSE without alignment, after SE(3) (Umeyama) and after 4-DoF (x, y, z, yaw).
    pub ate_rmse_m: f64,
    pub ate_rmse_se3_m: f64,
    pub ate_rmse_4dof_m: f64,
    /// RMS orientation error angle, no alignment, deg.
    pub orientation_rmse_deg: f64,
    /// RPE per requested segment length (lengths longer than the path are left out).
    pub rpe: Vec<RpeStats>,
    pub nees_position_mean: Option<f64>,
    pub nees_position_in_95: Option<f64>,
    pub nees_orientation_mean: Option<f64>,
    pub nees_orientation_in_95: Option<f64>,
    /// Two-sided χ²(3) bounds used for the `_in_95` shares.
    pub nees_bounds: [f64; 2],
    pub calibration_translation_error_m: Option<f64>,
    pub calibration_rotation_error_deg: Option<f64>,
    /// The final calibration's NEES, 6 degrees of freedom (6 on average for a consistent
    /// filter), when the truth and the estimate's σ are given.
    pub calibration_nees: Option<f64>,
    pub imu_propagation_us: Option<Spread>,
    pub radar_scan_ms: Option<Spread>,
    pub realtime_factor: Option<f64>,
}

/// Evaluates `estimate` against `truth` (no NEES).
pub fn evaluate(estimate: &[StampedPose], truth: &[StampedPose], options: &EvalOptions) -> Result<Metrics, EvalError> {
    evaluate_inner(estimate, truth, None, options)
}

/// As [`evaluate`], plus position and orientation NEES; `covariances[i]` belongs to
/// `estimate[i]`.
pub fn evaluate_with_covariances(
    estimate: &[StampedPose],
    truth: &[StampedPose],
    covariances: &[PoseCovariance],
    options: &EvalOptions,
) -> Result<Metrics, EvalError> {
    if covariances.len() != estimate.len() {
        return Err(EvalError::CovarianceLength { expected: estimate.len(), got: covariances.len() });
    }
    evaluate_inner(estimate, truth, Some(covariances), options)
}

/// Fewest pairs for a meaningful SE(3) alignment (three non-collinear points).
const MIN_PAIRS: usize = 3;

fn check(poses: &[StampedPose], which: &'static str) -> Result<(), EvalError> {
    if poses.is_empty() {
        return Err(EvalError::Empty(which));
    }
    for (index, p) in poses.iter().enumerate() {
        let finite = p.position.iter().chain(p.orientation.coords.iter()).all(|x| x.is_finite());
        if !finite {
            return Err(EvalError::NonFinite { which, index });
        }
        if index > 0 && p.t < poses[index - 1].t {
            return Err(EvalError::NotSorted { which, index });
        }
    }
    Ok(())
}

fn check_options(o: &EvalOptions) -> Result<(), EvalError> {
    if !(o.max_time_diff_s.is_finite() && o.max_time_diff_s >= 0.0) {
        return Err(EvalError::InvalidOption(format!("max_time_diff_s = {}", o.max_time_diff_s)));
    }
    if let Some(d) = o.rpe_deltas_m.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        return Err(EvalError::InvalidOption(format!("RPE segment length {d} m")));
    }
    if !(o.nees_confidence > 0.0 && o.nees_confidence < 1.0) {
        return Err(EvalError::InvalidOption(format!("nees_confidence = {}", o.nees_confidence)));
    }
    Ok(())
}

fn isometry(p: &StampedPose) -> Isometry3<f64> {
    Isometry3::from_parts(Translation3::from(p.position), p.orientation)
}

fn evaluate_inner(
    estimate: &[StampedPose],
    truth: &[StampedPose],
    covariances: Option<&[PoseCovariance]>,
    options: &EvalOptions,
) -> Result<Metrics, EvalError> {
    check_options(options)?;
    check(estimate, "estimate")?;
    check(truth, "truth")?;
    let max_diff_ns = (options.max_time_diff_s * 1e9).round() as i64;
    let t_gt: Vec<_> = truth.iter().map(|p| p.t).collect();
    let t_est: Vec<_> = estimate.iter().map(|p| p.t).collect();
    let pairs = association::associate(&t_gt, &t_est, max_diff_ns);
    if pairs.is_empty() {
        return Err(EvalError::NoOverlap { max_diff_s: options.max_time_diff_s });
    }
    if pairs.len() < MIN_PAIRS {
        return Err(EvalError::TooFewPairs { needed: MIN_PAIRS, got: pairs.len() });
    }
    let gt: Vec<&StampedPose> = pairs.iter().map(|p| &truth[p.truth]).collect();
    let est: Vec<&StampedPose> = pairs.iter().map(|p| &estimate[p.estimate]).collect();
    let p_gt: Vec<Vector3<f64>> = gt.iter().map(|p| p.position).collect();
    let p_est: Vec<Vector3<f64>> = est.iter().map(|p| p.position).collect();

    let distance_m = metrics::path_length(&p_gt);
    let mae = metrics::mae_per_axis(&p_est, &p_gt);
    let final_error_m = match (p_est.last(), p_gt.last()) {
        (Some(e), Some(g)) => (e - g).norm(),
        _ => 0.0,
    };
    let aligned_rmse = |t: Option<Isometry3<f64>>| -> f64 {
        // Alignment only fails on degenerate input already rejected; fall back to none.
        let t = t.unwrap_or_else(Isometry3::identity);
        let moved: Vec<_> = p_est.iter().map(|p| t.transform_point(&(*p).into()).coords).collect();
        metrics::rmse(&moved, &p_gt)
    };

    let iso_gt: Vec<_> = gt.iter().map(|p| isometry(p)).collect();
    let iso_est: Vec<_> = est.iter().map(|p| isometry(p)).collect();
    let rpe = options.rpe_deltas_m.iter().filter_map(|&d| rpe::rpe(&iso_gt, &iso_est, d)).collect();

    let bounds = nees::chi2_bounds(options.nees_confidence, 3);
    let (nees_p, nees_r) = match covariances {
        Some(c) => nees_of(&pairs, estimate, truth, c, bounds)?,
        None => (None, None),
    };
    let calib = options.calibration.map(|(e, t)| metrics::calibration_error(&e, &t));
    let q_gt: Vec<_> = gt.iter().map(|p| p.orientation).collect();
    let q_est: Vec<_> = est.iter().map(|p| p.orientation).collect();

    Ok(Metrics {
        pairs: pairs.len(),
        truth_poses: truth.len(),
        estimate_poses: estimate.len(),
        duration_s: match (gt.first(), gt.last()) {
            (Some(a), Some(b)) => b.t.seconds_since(a.t),
            _ => 0.0,
        },
        distance_m,
        mae_x_m: mae.x,
        mae_y_m: mae.y,
        mae_z_m: mae.z,
        mae_norm_m: mae.norm(),
        final_error_m,
        final_drift_percent: (distance_m > 0.0).then(|| 100.0 * final_error_m / distance_m),
        ate_rmse_m: metrics::rmse(&p_est, &p_gt),
        ate_rmse_se3_m: aligned_rmse(align::umeyama_se3(&p_est, &p_gt)),
        ate_rmse_4dof_m: aligned_rmse(align::align_4dof(&p_est, &p_gt)),
        orientation_rmse_deg: metrics::orientation_rmse_deg(&q_est, &q_gt),
        rpe,
        nees_position_mean: nees_p.as_ref().map(|s| s.mean),
        nees_position_in_95: nees_p.as_ref().map(|s| s.in_bounds),
        nees_orientation_mean: nees_r.as_ref().map(|s| s.mean),
        nees_orientation_in_95: nees_r.as_ref().map(|s| s.in_bounds),
        nees_bounds: bounds,
        calibration_translation_error_m: calib.map(|c| c.0),
        calibration_rotation_error_deg: calib.map(|c| c.1),
        calibration_nees: options
            .calibration
            .zip(options.calibration_sigmas)
            .map(|((estimate, truth), sigmas)| metrics::extrinsics_in_sigmas(&truth, &estimate, &sigmas)),
        imu_propagation_us: options.timing.imu_propagation_us,
        radar_scan_ms: options.timing.radar_scan_ms,
        realtime_factor: options.timing.realtime_factor,
    })
}

type NeesPair = (Option<NeesStats>, Option<NeesStats>);

fn nees_of(
    pairs: &[association::Pair],
    estimate: &[StampedPose],
    truth: &[StampedPose],
    cov: &[PoseCovariance],
    bounds: [f64; 2],
) -> Result<NeesPair, EvalError> {
    let (mut pos, mut rot) = (Vec::with_capacity(pairs.len()), Vec::with_capacity(pairs.len()));
    for p in pairs {
        let (e, g) = (&estimate[p.estimate], &truth[p.truth]);
        let c = cov.get(p.estimate).ok_or(EvalError::CovarianceLength { expected: estimate.len(), got: cov.len() })?;
        let bad = |which| EvalError::CovarianceNotPositiveDefinite { which, index: p.estimate };
        pos.push(nees::nees(&(e.position - g.position), &c.position).ok_or(bad("position"))?);
        let d = nees::orientation_error(&e.orientation, &g.orientation);
        rot.push(nees::nees(&d, &c.orientation).ok_or(bad("orientation"))?);
    }
    Ok((nees::summarize(&pos, bounds), nees::summarize(&rot, bounds)))
}

#[cfg(test)]
mod tests;
