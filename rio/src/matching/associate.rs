//! Gated one-to-one association of predicted points with detections.
//!
//! Each prediction (a trail's newest point or a landmark, expressed in the current
//! radar frame) comes with a covariance; each detection with its own. The cost of a
//! pair is the squared Mahalanobis distance `Δᵀ (Σ_pred + Σ_det)⁻¹ Δ`; pairs above the
//! chi-squared gate (3 DOF) are forbidden, and the Hungarian algorithm picks the
//! assignment of least total cost.

use super::hungarian;
use nalgebra::{Matrix3, Vector3};

/// A point with its covariance (radar frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UncertainPoint {
    pub point: Vector3<f64>,
    pub covariance: Matrix3<f64>,
}

/// The squared Mahalanobis distance of two uncertain points, or infinity if their
/// summed covariance is singular.
pub fn mahalanobis2(a: &UncertainPoint, b: &UncertainPoint) -> f64 {
    let d = a.point - b.point;
    match (a.covariance + b.covariance).cholesky() {
        Some(c) => d.dot(&c.solve(&d)),
        None => f64::INFINITY,
    }
}

/// Pairs `(prediction index, detection index)`, one-to-one, each within `gate`
/// (a squared Mahalanobis distance, e.g. the chi-squared 0.99 quantile with 3 DOF).
///
/// A pair is also dropped when it is ambiguous: when another detection is within
/// `ambiguity_margin` (in squared Mahalanobis units) of the chosen one for the same
/// prediction, or another prediction for the same detection. A radar misses many
/// detections from scan to scan; without this test a trail whose scatterer was not
/// detected is matched to a neighbouring one, and a range-only update cannot tell.
pub fn associate(
    predictions: &[UncertainPoint],
    detections: &[UncertainPoint],
    gate: f64,
    ambiguity_margin: f64,
) -> Vec<(usize, usize)> {
    if predictions.is_empty() || detections.is_empty() {
        return Vec::new();
    }
    // Cheap Euclidean pre-gate: farther than 6 summed standard deviations never passes.
    let spread = |u: &UncertainPoint| u.covariance.trace().max(0.0).sqrt();
    let costs: Vec<f64> = predictions
        .iter()
        .flat_map(|p| {
            detections.iter().map(move |d| {
                let reach = 6.0 * (spread(p) + spread(d)) + 1e-9;
                if (p.point - d.point).norm() > reach {
                    f64::INFINITY
                } else {
                    mahalanobis2(p, d)
                }
            })
        })
        .collect();
    let cols = detections.len();
    let rows = predictions.len();
    let pairs = hungarian::assign_with(rows, cols, gate, |r, c| costs[r * cols + c]).pairs;
    pairs
        .into_iter()
        .filter(|&(r, c)| {
            let best = costs[r * cols + c];
            let rival_detection = (0..cols).filter(|&k| k != c).any(|k| costs[r * cols + k] < best + ambiguity_margin);
            let rival_prediction = (0..rows).filter(|&k| k != r).any(|k| costs[k * cols + c] < best + ambiguity_margin);
            !(rival_detection || rival_prediction)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn up(x: f64, y: f64, sigma: f64) -> UncertainPoint {
        UncertainPoint { point: Vector3::new(x, y, 0.0), covariance: Matrix3::identity() * sigma * sigma }
    }

    #[test]
    fn nearest_consistent_pairs_within_the_gate() {
        let preds = [up(1.0, 0.0, 0.05), up(2.0, 0.0, 0.05), up(9.0, 9.0, 0.05)];
        let dets = [up(2.02, 0.0, 0.05), up(1.01, 0.01, 0.05), up(5.0, 5.0, 0.05)];
        let mut pairs = associate(&preds, &dets, eskf::chi2::quantile(0.99, 3), 0.0);
        pairs.sort();
        assert_eq!(pairs, vec![(0, 1), (1, 0)]);
    }

    #[test]
    fn ambiguous_pairs_are_dropped() {
        // Two detections equally close to one prediction: neither is trusted.
        let preds = [up(1.0, 0.0, 0.1)];
        let dets = [up(1.05, 0.0, 0.1), up(0.95, 0.0, 0.1)];
        assert!(associate(&preds, &dets, 11.3, 2.0).is_empty());
        assert_eq!(associate(&preds, &dets, 11.3, 0.0).len(), 1);
    }
}
