//! Gated one-to-one association of predicted points with detections.
//!
//! Each prediction (a trail's newest point or a landmark, expressed in the current
//! radar frame) comes with a covariance; each detection with its own. The cost of a
//! pair is the squared Mahalanobis distance `Δᵀ (Σ_pred + Σ_det)⁻¹ Δ`; pairs above the
//! chi-squared gate (3 DOF) are forbidden, and a pair is made only between mutual
//! nearest neighbours that no rival comes close to (docs/rio-algorithms.md,
//! "Association").

use super::cells::Cells;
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
    inverse_quadratic_form(&(a.covariance + b.covariance), &(a.point - b.point)).unwrap_or(f64::INFINITY)
}

/// `dᵀ C⁻¹ d` through the Cholesky factor `C = L Lᵀ` (`|L⁻¹ d|²`), unrolled for 3 × 3:
/// association scores every nearby pair of every scan with it, and the general
/// factorisation costs several times more. None unless `C` is positive definite (the
/// lower triangle is read).
pub fn inverse_quadratic_form(c: &Matrix3<f64>, d: &Vector3<f64>) -> Option<f64> {
    let positive_sqrt = |x: f64| (x > 0.0).then(|| x.sqrt());
    let l00 = positive_sqrt(c[(0, 0)])?;
    let (l10, l20) = (c[(1, 0)] / l00, c[(2, 0)] / l00);
    let l11 = positive_sqrt(c[(1, 1)] - l10 * l10)?;
    let l21 = (c[(2, 1)] - l20 * l10) / l11;
    let l22 = positive_sqrt(c[(2, 2)] - l20 * l20 - l21 * l21)?;
    let y0 = d[0] / l00;
    let y1 = (d[1] - l10 * y0) / l11;
    let y2 = (d[2] - l20 * y0 - l21 * y1) / l22;
    Some(y0 * y0 + y1 * y1 + y2 * y2)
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
/// A pair is made when each is the other's nearest, by a clear margin: the detection is
/// the prediction's cheapest, every other detection costs at least `ambiguity_margin`
/// (in squared Mahalanobis units) more, and the same holds for the prediction among the
/// detection's predictions. A radar misses many detections from scan to scan; without
/// the margin a trail whose scatterer was not detected is matched to a neighbouring one,
/// and a range-only update cannot tell. The margin can only see neighbours detected in
/// the same scan; the `crowded` flags let the caller remember them (the estimator
/// retires a crowded landmark).
///
/// Only pairs within a Euclidean radius of each other are scored (a grid over the
/// detections), so the work grows with the points and their near neighbours, not with
/// their product.
pub fn associate(
    predictions: &[UncertainPoint],
    detections: &[UncertainPoint],
    gate: f64,
    ambiguity_margin: f64,
) -> Association {
    let margin = ambiguity_margin.max(0.0);
    let mut rows = vec![Nearest::default(); predictions.len()];
    let mut cols = vec![Nearest::default(); detections.len()];
    let mut crowded = vec![false; predictions.len()];
    let grid = Grid::new(detections, gate + margin, predictions);
    for (r, p) in predictions.iter().enumerate() {
        let mut inside = 0;
        grid.for_each_near(p, |c| {
            let cost = mahalanobis2(p, &detections[c]);
            if cost <= gate + margin {
                rows[r].offer(cost, c);
                cols[c].offer(cost, r);
                inside += usize::from(cost <= gate);
            }
        });
        crowded[r] = inside >= 2;
    }
    let (mut pairs, mut costs) = (Vec::new(), Vec::new());
    for (r, row) in rows.iter().enumerate() {
        let Some((cost, c)) = row.best else { continue };
        let col = &cols[c];
        let mutual = col.best.is_some_and(|(_, rr)| rr == r);
        if cost <= gate && mutual && row.second >= cost + margin && col.second >= cost + margin {
            pairs.push((r, c));
            costs.push(cost);
        }
    }
    Association { pairs, costs, crowded }
}

/// The cheapest candidate seen so far and the second-cheapest cost.
#[derive(Clone, Copy, Debug)]
struct Nearest {
    best: Option<(f64, usize)>,
    second: f64,
}

impl Default for Nearest {
    fn default() -> Self {
        Nearest { best: None, second: f64::INFINITY }
    }
}

impl Nearest {
    /// Candidates come in increasing index order, so ties keep the lowest index.
    fn offer(&mut self, cost: f64, index: usize) {
        match self.best {
            Some((best, _)) if cost >= best => self.second = self.second.min(cost),
            Some((best, _)) => {
                self.second = best;
                self.best = Some((cost, index));
            }
            None => self.best = Some((cost, index)),
        }
    }
}

/// Up to this many (prediction, detection) pairs, every pair is scored without a grid.
const DENSE_PAIRS: usize = 4096;

/// Detections hashed into cubic cells of side `h`, the largest Euclidean distance at
/// which any pair can still be within `bound`: `Δᵀ C⁻¹ Δ ≥ |Δ|² / λ_max(C) ≥ |Δ|² / tr C`,
/// so a pair with `|Δ|² > bound · tr C` can neither pass the gate nor rival a pair that
/// does, and `tr C ≤` the largest prediction trace plus the largest detection trace.
struct Grid {
    bound: f64,
    /// None: every pair is scored.
    cells: Option<Cells>,
    detections: Vec<(Vector3<f64>, f64)>,
}

impl Grid {
    fn new(detections: &[UncertainPoint], bound: f64, predictions: &[UncertainPoint]) -> Self {
        let max_trace = |points: &[UncertainPoint]| points.iter().map(|p| p.covariance.trace()).fold(0.0, f64::max);
        let h = (bound * (max_trace(detections) + max_trace(predictions))).sqrt();
        let detections_traced = detections.iter().map(|d| (d.point, d.covariance.trace())).collect();
        // No cells: every pair is scored. Cheaper than hashing for the few dozen points per
        // scan of a single-chip radar.
        let dense = !(h.is_finite() && h > 0.0) || detections.len() * predictions.len() <= DENSE_PAIRS;
        let cells = (!dense).then(|| {
            let mut cells = Cells::new(h);
            detections.iter().enumerate().for_each(|(i, d)| cells.insert(&d.point, i));
            cells
        });
        Grid { bound, cells, detections: detections_traced }
    }

    /// Calls `f` with every detection that may be within the bound of `p`, in increasing
    /// index order.
    fn for_each_near(&self, p: &UncertainPoint, f: impl FnMut(usize)) {
        let trace = p.covariance.trace();
        let near = |i: usize| {
            let (d, t) = self.detections[i];
            (p.point - d).norm_squared() <= self.bound * (trace + t)
        };
        let Some(cells) = &self.cells else {
            (0..self.detections.len()).filter(|&i| near(i)).for_each(f);
            return;
        };
        let mut found: Vec<usize> = cells.near(&p.point).filter(|&i| near(i)).collect();
        found.sort_unstable();
        found.into_iter().for_each(f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn up(x: f64, y: f64, sigma: f64) -> UncertainPoint {
        UncertainPoint { point: Vector3::new(x, y, 0.0), covariance: Matrix3::identity() * sigma * sigma }
    }

    #[test]
    fn the_unrolled_quadratic_form_is_the_general_one() {
        let mut state = 11u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for _ in 0..1000 {
            let a = Matrix3::from_fn(|_, _| next());
            let c = a * a.transpose() + Matrix3::identity() * 1e-3;
            let d = Vector3::from_fn(|_, _| next());
            let general = d.dot(&c.cholesky().unwrap().solve(&d));
            let unrolled = inverse_quadratic_form(&c, &d).unwrap();
            assert!((unrolled - general).abs() <= 1e-9 * general.max(1.0), "{unrolled} vs {general}");
        }
        let singular = Matrix3::new(1.0, 1.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0);
        assert_eq!(inverse_quadratic_form(&singular, &Vector3::x()), None);
        assert_eq!(inverse_quadratic_form(&(Matrix3::identity() * f64::NAN), &Vector3::x()), None);
        assert_eq!(inverse_quadratic_form(&-Matrix3::identity(), &Vector3::x()), None);
    }

    #[test]
    fn nearest_consistent_pairs_within_the_gate() {
        let preds = [up(1.0, 0.0, 0.05), up(2.0, 0.0, 0.05), up(9.0, 9.0, 0.05)];
        let dets = [up(2.02, 0.0, 0.05), up(1.01, 0.01, 0.05), up(5.0, 5.0, 0.05)];
        let found = associate(&preds, &dets, eskf::chi2::quantile(0.99, 3), 0.0);
        assert_eq!(found.pairs, vec![(0, 1), (1, 0)]);
        assert_eq!(found.crowded, vec![false; 3]);
    }

    /// The grid finds exactly the pairs of the definition, scored on every pair.
    #[test]
    fn the_grid_agrees_with_scoring_every_pair() {
        let mut state = 7u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        for _ in 0..300 {
            // Up to 120 x 120: both the dense path and the grid (beyond DENSE_PAIRS).
            let (rows, cols) = (1 + (next() * 120.0) as usize, 1 + (next() * 120.0) as usize);
            let mut cloud = |n: usize| -> Vec<UncertainPoint> {
                (0..n).map(|_| up(next() * 4.0, next() * 4.0, 0.02 + 0.1 * next())).collect()
            };
            let (preds, dets) = (cloud(rows), cloud(cols));
            let (gate, margin) = (11.3, 4.0);
            let found = associate(&preds, &dets, gate, margin);
            let cost = |r: usize, c: usize| mahalanobis2(&preds[r], &dets[c]);
            let mut expected = Vec::new();
            for r in 0..rows {
                let best = (0..cols).min_by(|&a, &b| cost(r, a).total_cmp(&cost(r, b))).unwrap();
                let b = cost(r, best);
                let clear_row = (0..cols).all(|k| k == best || cost(r, k) >= b + margin);
                let best_row = (0..rows).min_by(|&a, &bb| cost(a, best).total_cmp(&cost(bb, best))).unwrap();
                let clear_col = (0..rows).all(|k| k == r || cost(k, best) >= b + margin);
                if b <= gate && clear_row && clear_col && best_row == r {
                    expected.push((r, best));
                }
            }
            assert_eq!(found.pairs, expected);
        }
    }

    /// A pair the other side cannot prefer is kept even where a maximum matching would have
    /// moved it (the Hungarian assignment matched more rows here and then lost both pairs
    /// to the margin).
    #[test]
    fn a_clear_mutual_pair_is_kept() {
        let preds = [up(0.0, 0.0, 0.1), up(0.7, 0.0, 0.1)];
        let dets = [up(0.02, 0.0, 0.1), up(-0.6, 0.0, 0.1)];
        let found = associate(&preds, &dets, 30.0, 4.0);
        assert_eq!(found.pairs, vec![(0, 0)]);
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
