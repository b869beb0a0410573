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

/// What [`associate`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Association {
    /// `(prediction index, detection index)`, one-to-one, sorted.
    pub pairs: Vec<(usize, usize)>,
    /// The cost (squared Mahalanobis distance) of each pair, aligned with `pairs`.
    pub costs: Vec<f64>,
    /// Per prediction: two or more detections fell inside its gate. Its scatterer has a
    /// neighbour the radar cannot tell from it at this noise level, whether or not a pair
    /// was made this time.
    pub crowded: Vec<bool>,
}

/// Pairs `(prediction index, detection index)`, one-to-one, each within `gate`
/// (a squared Mahalanobis distance, e.g. the chi-squared 0.99 quantile with 3 DOF).
///
/// A pair is also dropped when it is ambiguous: when another detection is within
/// `ambiguity_margin` (in squared Mahalanobis units) of the chosen one for the same
/// prediction, or another prediction for the same detection. A radar misses many
/// detections from scan to scan; without this test a trail whose scatterer was not
/// detected is matched to a neighbouring one, and a range-only update cannot tell.
/// The test can only see neighbours detected in the same scan; the `crowded` flags let
/// the caller remember them (the estimator retires a crowded landmark).
pub fn associate(
    predictions: &[UncertainPoint],
    detections: &[UncertainPoint],
    gate: f64,
    ambiguity_margin: f64,
) -> Association {
    if predictions.is_empty() || detections.is_empty() {
        return Association { pairs: Vec::new(), costs: Vec::new(), crowded: vec![false; predictions.len()] };
    }
    // Exact Euclidean pre-gate: Δᵀ C⁻¹ Δ ≥ |Δ|² / λ_max(C) ≥ |Δ|² / tr(C), so a pair with
    // |Δ|² > (gate + margin) tr(C) can neither pass the gate nor rival a pair that does.
    let bound = gate + ambiguity_margin.max(0.0);
    let costs: Vec<f64> = predictions
        .iter()
        .flat_map(|p| {
            detections.iter().map(move |d| {
                let trace = p.covariance.trace() + d.covariance.trace();
                if (p.point - d.point).norm_squared() > bound * trace {
                    f64::INFINITY
                } else {
                    mahalanobis2(p, d)
                }
            })
        })
        .collect();
    let cols = detections.len();
    let rows = predictions.len();
    let pairs: Vec<(usize, usize)> = assign_by_components(rows, cols, gate, &costs)
        .into_iter()
        .filter(|&(r, c)| {
            let best = costs[r * cols + c];
            let rival_detection = (0..cols).filter(|&k| k != c).any(|k| costs[r * cols + k] < best + ambiguity_margin);
            let rival_prediction = (0..rows).filter(|&k| k != r).any(|k| costs[k * cols + c] < best + ambiguity_margin);
            !(rival_detection || rival_prediction)
        })
        .collect();
    let crowded =
        (0..rows).map(|r| costs[r * cols..(r + 1) * cols].iter().filter(|&&c| c <= gate).count() >= 2).collect();
    let pair_costs = pairs.iter().map(|&(r, c)| costs[r * cols + c]).collect();
    Association { pairs, costs: pair_costs, crowded }
}

/// The Hungarian assignment, solved separately on each connected component of the
/// graph of allowed pairs: gated radar associations split into many small clusters,
/// and the O(n³) solver on each is far cheaper than on the whole matrix. The result is
/// the same, since no allowed pair links two components.
fn assign_by_components(rows: usize, cols: usize, gate: f64, costs: &[f64]) -> Vec<(usize, usize)> {
    let allowed = |r: usize, c: usize| costs[r * cols + c] <= gate;
    // Union-find over rows 0..rows and columns rows..rows+cols.
    let mut parent: Vec<usize> = (0..rows + cols).collect();
    fn find(parent: &mut [usize], mut i: usize) -> usize {
        while parent[i] != i {
            parent[i] = parent[parent[i]];
            i = parent[i];
        }
        i
    }
    for r in 0..rows {
        for c in 0..cols {
            if allowed(r, c) {
                let (a, b) = (find(&mut parent, r), find(&mut parent, rows + c));
                parent[a] = b;
            }
        }
    }
    let mut components: std::collections::BTreeMap<usize, (Vec<usize>, Vec<usize>)> = Default::default();
    for r in 0..rows {
        if (0..cols).any(|c| allowed(r, c)) {
            let root = find(&mut parent, r);
            components.entry(root).or_default().0.push(r);
        }
    }
    for c in 0..cols {
        let root = find(&mut parent, rows + c);
        if let Some(comp) = components.get_mut(&root) {
            comp.1.push(c);
        }
    }
    let mut pairs = Vec::new();
    for (comp_rows, comp_cols) in components.values() {
        let sub = hungarian::assign_with(comp_rows.len(), comp_cols.len(), gate, |i, j| {
            costs[comp_rows[i] * cols + comp_cols[j]]
        });
        pairs.extend(sub.pairs.into_iter().map(|(i, j)| (comp_rows[i], comp_cols[j])));
    }
    pairs.sort_unstable();
    pairs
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
        let found = associate(&preds, &dets, eskf::chi2::quantile(0.99, 3), 0.0);
        assert_eq!(found.pairs, vec![(0, 1), (1, 0)]);
        assert_eq!(found.crowded, vec![false; 3]);
    }

    /// Solving per component gives the same pairs as one Hungarian on the whole matrix.
    #[test]
    fn components_agree_with_the_whole_assignment() {
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        for _ in 0..200 {
            let (rows, cols) = (1 + (next() * 12.0) as usize, 1 + (next() * 12.0) as usize);
            let costs: Vec<f64> =
                (0..rows * cols).map(|_| if next() < 0.25 { next() * 10.0 } else { f64::INFINITY }).collect();
            let whole = hungarian::assign_with(rows, cols, 8.0, |r, c| costs[r * cols + c]);
            let split = assign_by_components(rows, cols, 8.0, &costs);
            let total = |p: &[(usize, usize)]| p.iter().map(|&(r, c)| costs[r * cols + c]).sum::<f64>();
            assert_eq!(split.len(), whole.pairs.len());
            assert!((total(&split) - whole.total_cost).abs() < 1e-9);
        }
    }

    #[test]
    fn ambiguous_pairs_are_dropped() {
        // Two detections equally close to one prediction: neither is trusted.
        let preds = [up(1.0, 0.0, 0.1)];
        let dets = [up(1.05, 0.0, 0.1), up(0.95, 0.0, 0.1)];
        let strict = associate(&preds, &dets, 11.3, 2.0);
        assert!(strict.pairs.is_empty());
        assert_eq!(strict.crowded, vec![true]);
        let lax = associate(&preds, &dets, 11.3, 0.0);
        assert_eq!(lax.pairs.len(), 1);
        assert_eq!(lax.crowded, vec![true], "crowded whether or not a pair was made");
    }

    #[test]
    fn a_neighbour_outside_the_gate_does_not_crowd() {
        let preds = [up(1.0, 0.0, 0.05)];
        let dets = [up(1.01, 0.0, 0.05), up(2.0, 0.0, 0.05)];
        let found = associate(&preds, &dets, 11.3, 2.0);
        assert_eq!(found.pairs, vec![(0, 0)]);
        assert_eq!(found.crowded, vec![false]);
        assert_eq!(found.costs, vec![mahalanobis2(&preds[0], &dets[0])]);
        assert_eq!(
            associate(&preds, &[], 11.3, 2.0),
            Association { pairs: vec![], costs: vec![], crowded: vec![false] }
        );
    }
}
