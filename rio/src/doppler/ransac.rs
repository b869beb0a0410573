//! Radar ego-velocity from one scan's Dopplers: 3-point RANSAC and a least-squares
//! refit on the inliers, as in Doer and Trommer's EKF-RIO (MFI 2020).
//!
//! Model (docs/conventions.md): a static point at unit direction `u_i` (radar frame)
//! has `doppler_i = −u_iᵀ v_R`, with `v_R` the radar's velocity in the radar frame.
//! Three points with linearly independent directions fix `v_R`; moving targets and
//! multipath returns are the outliers. docs/rio-algorithms.md states the defaults.

use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use sensors::data::RadarPoint;
use sensors::trajectory::GaussianRng;
use serde::{Deserialize, Serialize};

/// Tuning of [`estimate_ego_velocity`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RansacConfig {
    /// A point is an inlier when `|doppler_i + u_iᵀ v| ≤` this, m/s. Default 0.15
    /// (about 3 σ of an AWR1843's Doppler noise indoors).
    pub inlier_threshold_m_s: f64,
    /// Wanted probability that at least one 3-point sample is outlier-free. Default 0.9999.
    pub success_probability: f64,
    /// Assumed fraction of outliers in a scan, in [0, 1). Default 0.4.
    pub outlier_ratio: f64,
    /// Cap on the number of hypotheses. Default 200.
    pub max_iterations: usize,
    /// Fewest inliers for an accepted estimate, at least 3. Default 6.
    pub min_inliers: usize,
    /// Samples whose unit directions span a volume `|det[u_1 u_2 u_3]|` below this
    /// are skipped as near-coplanar (1 = orthogonal, 0 = coplanar). Default 0.01.
    pub min_sample_determinant: f64,
    /// Largest accepted condition number (σ_max / σ_min) of the inliers' stacked unit
    /// directions. Default 1000: a numerical guard only, the covariance carries the
    /// geometry's real weakness.
    pub max_condition_number: f64,
    /// Doppler noise σ for the covariance, m/s. Default None: estimated from the
    /// inliers' residuals, `sqrt(RSS / (m − 3))`.
    pub doppler_sigma_m_s: Option<f64>,
}

impl Default for RansacConfig {
    fn default() -> Self {
        RansacConfig {
            inlier_threshold_m_s: 0.15,
            success_probability: 0.9999,
            outlier_ratio: 0.4,
            max_iterations: 200,
            min_inliers: 6,
            min_sample_determinant: 0.01,
            max_condition_number: 1000.0,
            doppler_sigma_m_s: None,
        }
    }
}

/// Why no ego-velocity was estimated. Never a panic, never a NaN velocity.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum RansacError {
    #[error("invalid RANSAC configuration: {0}")]
    InvalidConfig(&'static str),
    #[error("{usable} usable points (finite, off the origin), {required} required")]
    TooFewPoints { usable: usize, required: usize },
    #[error("no 3-point sample spans all three directions (points collinear or coplanar with the radar)")]
    DegenerateGeometry,
    #[error("best hypothesis has {found} inliers, {required} required")]
    TooFewInliers { found: usize, required: usize },
    #[error("inlier directions do not constrain all three velocity axes (condition number {condition_number})")]
    IllConditioned { condition_number: f64 },
}

/// The accepted ego-velocity of one scan.
#[derive(Clone, Debug, PartialEq)]
pub struct EgoVelocityEstimate {
    /// Least-squares `v_R` on the inliers, radar frame, m/s.
    pub velocity: Vector3<f64>,
    /// `σ² (AᵀA)⁻¹`, (m/s)², with `A` the inliers' stacked unit directions.
    pub covariance: Matrix3<f64>,
    /// Indices into the input slice, ascending.
    pub inliers: Vec<usize>,
    /// The σ used in the covariance, m/s (configured or estimated).
    pub doppler_sigma: f64,
    /// σ_max / σ_min of `A`.
    pub condition_number: f64,
    /// Non-degenerate hypotheses scored.
    pub hypotheses: usize,
}

impl RansacConfig {
    pub fn validate(&self) -> Result<(), RansacError> {
        let fail = |what| Err(RansacError::InvalidConfig(what));
        if !(self.inlier_threshold_m_s.is_finite() && self.inlier_threshold_m_s > 0.0) {
            return fail("inlier_threshold_m_s must be finite and positive");
        }
        if !(self.success_probability > 0.0 && self.success_probability < 1.0) {
            return fail("success_probability must be in (0, 1)");
        }
        if !(0.0..1.0).contains(&self.outlier_ratio) {
            return fail("outlier_ratio must be in [0, 1)");
        }
        if self.max_iterations == 0 {
            return fail("max_iterations must be at least 1");
        }
        if self.min_inliers < 3 {
            return fail("min_inliers must be at least 3");
        }
        if !(0.0..1.0).contains(&self.min_sample_determinant) {
            return fail("min_sample_determinant must be in [0, 1)");
        }
        if !(self.max_condition_number.is_finite() && self.max_condition_number >= 1.0) {
            return fail("max_condition_number must be finite and at least 1");
        }
        if let Some(sigma) = self.doppler_sigma_m_s {
            if !(sigma.is_finite() && sigma > 0.0) {
                return fail("doppler_sigma_m_s must be finite and positive");
            }
        }
        Ok(())
    }

    /// Hypotheses needed so that one sample of 3 is outlier-free with the configured
    /// probability: `⌈ln(1 − p) / ln(1 − (1 − ε)³)⌉`, clamped to `[1, max_iterations]`.
    pub fn iteration_count(&self) -> usize {
        let all_inliers = (1.0 - self.outlier_ratio).powi(3);
        let fail_per_sample = 1.0 - all_inliers;
        if fail_per_sample <= 0.0 {
            return 1; // no outliers: any sample is clean
        }
        let needed = (1.0 - self.success_probability).ln() / fail_per_sample.ln();
        if needed.is_finite() {
            (needed.ceil().max(1.0) as usize).min(self.max_iterations)
        } else {
            self.max_iterations
        }
    }
}

/// One usable point: its unit direction, Doppler, and index in the input.
#[derive(Clone, Copy)]
struct Observation {
    direction: Vector3<f64>,
    doppler: f64,
    index: usize,
}

impl Observation {
    fn residual(&self, velocity: &Vector3<f64>) -> f64 {
        self.doppler + self.direction.dot(velocity)
    }
}

/// Estimates the radar ego-velocity from a scan's points (radar frame). `seed` makes
/// the sampling reproducible; vary it per scan (e.g. the scan index) if wanted.
/// Points that are non-finite or at the origin are ignored.
pub fn estimate_ego_velocity(
    points: &[RadarPoint],
    config: &RansacConfig,
    seed: u64,
) -> Result<EgoVelocityEstimate, RansacError> {
    config.validate()?;
    let observations: Vec<Observation> = points
        .iter()
        .enumerate()
        .filter_map(|(index, p)| {
            let range = p.position.norm();
            let usable = range > 0.0 && range.is_finite() && p.doppler.is_finite();
            usable.then(|| Observation { direction: p.position / range, doppler: p.doppler, index })
        })
        .collect();
    let required = config.min_inliers;
    if observations.len() < required {
        return Err(RansacError::TooFewPoints { usable: observations.len(), required });
    }

    let (hypothesis, hypotheses) = best_hypothesis(&observations, config, seed)?;
    let mut inliers = inliers_of(&observations, &hypothesis, config.inlier_threshold_m_s);
    if inliers.len() < required {
        return Err(RansacError::TooFewInliers { found: inliers.len(), required });
    }
    let mut fit = least_squares(&observations, &inliers, config)?;
    // One re-classification with the refit velocity: the 3-point hypothesis carries
    // the noise of three points, the refit that of all inliers.
    let refined = inliers_of(&observations, &fit.velocity, config.inlier_threshold_m_s);
    if refined != inliers && refined.len() >= required {
        if let Ok(refit) = least_squares(&observations, &refined, config) {
            fit = refit;
            inliers = refined;
        }
    }
    Ok(EgoVelocityEstimate {
        velocity: fit.velocity,
        covariance: fit.covariance,
        inliers: inliers.iter().map(|&k| observations[k].index).collect(),
        doppler_sigma: fit.sigma,
        condition_number: fit.condition_number,
        hypotheses,
    })
}

/// The best 3-point hypothesis (most inliers, then smallest inlier residual sum of
/// squares) and the number of non-degenerate hypotheses scored.
fn best_hypothesis(
    observations: &[Observation],
    config: &RansacConfig,
    seed: u64,
) -> Result<(Vector3<f64>, usize), RansacError> {
    let n = observations.len();
    let wanted = config.iteration_count();
    // Degenerate samples do not count as hypotheses, but the draws are bounded so a
    // (nearly) coplanar scan terminates.
    let max_draws = wanted.saturating_mul(10);
    let mut rng = GaussianRng::new(seed);
    let threshold = config.inlier_threshold_m_s;
    let mut best: Option<(usize, f64, Vector3<f64>)> = None;
    let mut scored = 0;
    let mut draws = 0;
    while scored < wanted && draws < max_draws {
        draws += 1;
        let [a, b, c] = distinct_triple(&mut rng, n);
        let Some(velocity) = solve_sample(&observations[a], &observations[b], &observations[c], config) else {
            continue;
        };
        scored += 1;
        let (mut count, mut sum_sq) = (0usize, 0.0);
        for o in observations {
            let r = o.residual(&velocity);
            if r.abs() <= threshold {
                count += 1;
                sum_sq += r * r;
            }
        }
        let better = match best {
            None => true,
            Some((best_count, best_sum_sq, _)) => count > best_count || (count == best_count && sum_sq < best_sum_sq),
        };
        if better {
            best = Some((count, sum_sq, velocity));
            if count == n && sum_sq == 0.0 {
                break; // cannot be beaten
            }
        }
    }
    best.map(|(_, _, v)| (v, scored)).ok_or(RansacError::DegenerateGeometry)
}

/// Three distinct indices in `0..n` (n ≥ 3), uniform.
fn distinct_triple(rng: &mut GaussianRng, n: usize) -> [usize; 3] {
    // Lemire's multiply-shift: unbiased enough for n far below 2^32.
    let mut below = |bound: usize| ((rng.next_u64() as u128 * bound as u128) >> 64) as usize;
    let a = below(n);
    let mut b = below(n - 1);
    if b >= a {
        b += 1;
    }
    let (low, high) = if a < b { (a, b) } else { (b, a) };
    let mut c = below(n - 2);
    if c >= low {
        c += 1;
    }
    if c >= high {
        c += 1;
    }
    [a, b, c]
}

/// Exact solution of `u_kᵀ v = −doppler_k` for three points, or None if their
/// directions are near-coplanar. Cramer's rule in vector form:
/// `v = (b_1 (u_2×u_3) + b_2 (u_3×u_1) + b_3 (u_1×u_2)) / (u_1 · (u_2×u_3))`.
fn solve_sample(p1: &Observation, p2: &Observation, p3: &Observation, config: &RansacConfig) -> Option<Vector3<f64>> {
    let (u1, u2, u3) = (&p1.direction, &p2.direction, &p3.direction);
    let c23 = u2.cross(u3);
    let det = u1.dot(&c23);
    let spans_space = det != 0.0 && det.abs() >= config.min_sample_determinant;
    if !spans_space {
        return None;
    }
    let v = (c23 * -p1.doppler + u3.cross(u1) * -p2.doppler + u1.cross(u2) * -p3.doppler) / det;
    v.iter().all(|x| x.is_finite()).then_some(v)
}

/// Positions (into `observations`) of the points within the threshold of `velocity`.
fn inliers_of(observations: &[Observation], velocity: &Vector3<f64>, threshold: f64) -> Vec<usize> {
    (0..observations.len()).filter(|&k| observations[k].residual(velocity).abs() <= threshold).collect()
}

struct LeastSquaresFit {
    velocity: Vector3<f64>,
    covariance: Matrix3<f64>,
    sigma: f64,
    condition_number: f64,
}

/// Minimises `Σ (u_kᵀ v + doppler_k)²` over the selected points by the normal
/// equations. The condition check first bounds cond(AᵀA) = cond(A)² (≤ 1e6 by
/// default), so the Cholesky solve loses at most about six of sixteen digits.
fn least_squares(
    observations: &[Observation],
    selected: &[usize],
    config: &RansacConfig,
) -> Result<LeastSquaresFit, RansacError> {
    let mut normal = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for &k in selected {
        let o = &observations[k];
        normal += o.direction * o.direction.transpose();
        rhs -= o.direction * o.doppler;
    }
    let eigenvalues = SymmetricEigen::new(normal).eigenvalues;
    let (low, high) = (eigenvalues.min(), eigenvalues.max());
    let condition_number = if low > 0.0 { (high / low).sqrt() } else { f64::INFINITY };
    let well_conditioned = condition_number <= config.max_condition_number;
    if !well_conditioned {
        return Err(RansacError::IllConditioned { condition_number });
    }
    let ill = || RansacError::IllConditioned { condition_number };
    let cholesky = normal.cholesky().ok_or_else(ill)?;
    let velocity = cholesky.solve(&rhs);
    let m = selected.len();
    let sigma = match config.doppler_sigma_m_s {
        Some(sigma) => sigma,
        None if m > 3 => {
            let rss: f64 = selected.iter().map(|&k| observations[k].residual(&velocity).powi(2)).sum();
            (rss / (m - 3) as f64).sqrt()
        }
        // Three points fit exactly: fall back to the spread the inlier band allows
        // (a uniform distribution on ±threshold).
        None => config.inlier_threshold_m_s / 3f64.sqrt(),
    };
    let covariance = cholesky.solve(&Matrix3::identity()) * (sigma * sigma);
    let finite = velocity.iter().chain(covariance.iter()).all(|x| x.is_finite());
    if !finite {
        return Err(ill());
    }
    Ok(LeastSquaresFit { velocity, covariance, sigma, condition_number })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iteration_count_follows_the_formula() {
        let c = RansacConfig::default();
        // ln(1e-4) / ln(1 - 0.6^3) = 37.3
        assert_eq!(c.iteration_count(), 38);
        assert_eq!(RansacConfig { outlier_ratio: 0.0, ..c.clone() }.iteration_count(), 1);
        assert_eq!(RansacConfig { outlier_ratio: 0.9, ..c.clone() }.iteration_count(), 200);
        assert_eq!(RansacConfig { outlier_ratio: 0.9, max_iterations: 7, ..c.clone() }.iteration_count(), 7);
        assert_eq!(RansacConfig { success_probability: 0.5, outlier_ratio: 0.01, ..c }.iteration_count(), 1);
    }

    #[test]
    fn triples_are_distinct_and_cover_the_range() {
        let mut rng = GaussianRng::new(3);
        let mut seen = [0usize; 5];
        for _ in 0..3000 {
            let [a, b, c] = distinct_triple(&mut rng, 5);
            assert!(a != b && b != c && a != c && a.max(b).max(c) < 5);
            for i in [a, b, c] {
                seen[i] += 1;
            }
        }
        assert!(seen.iter().all(|&s| (1600..2000).contains(&s)), "{seen:?}");
        for _ in 0..100 {
            let mut t = distinct_triple(&mut rng, 3);
            t.sort();
            assert_eq!(t, [0, 1, 2]);
        }
    }

    #[test]
    fn invalid_configs_are_rejected() {
        let c = RansacConfig::default();
        for bad in [
            RansacConfig { inlier_threshold_m_s: 0.0, ..c.clone() },
            RansacConfig { success_probability: 1.0, ..c.clone() },
            RansacConfig { outlier_ratio: 1.0, ..c.clone() },
            RansacConfig { outlier_ratio: f64::NAN, ..c.clone() },
            RansacConfig { max_iterations: 0, ..c.clone() },
            RansacConfig { min_inliers: 2, ..c.clone() },
            RansacConfig { min_sample_determinant: 1.0, ..c.clone() },
            RansacConfig { max_condition_number: f64::INFINITY, ..c.clone() },
            RansacConfig { doppler_sigma_m_s: Some(-1.0), ..c.clone() },
        ] {
            assert!(matches!(estimate_ego_velocity(&[], &bad, 0), Err(RansacError::InvalidConfig(_))), "{bad:?}");
        }
    }
}
