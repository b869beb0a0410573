//! How noisy the radar really is, learnt from the Doppler residuals of its static points.
//!
//! The residual of a static point about the radar velocity `v`, `r = d + ũᵀ v`, is the
//! Doppler noise plus the direction noise seen at that speed (docs/rio-models.md,
//! "Radar noise from the data"):
//!
//! ```text
//! E[r²] = a + κ c,   c = vᵀ Σ_u v   (Σ_u: the direction covariance of the configured angular sigmas)
//! ```
//!
//! `a` is the Doppler noise variance and `κ` the ratio of the true to the configured
//! angular variance. At rest `c ≈ 0` and the scans measure `a`; moving, they measure `κ`.
//! Both are fitted by weighted least squares over the static points (each point one
//! equation `r² = a + κ c`, with the variance of a square as its weight), with
//! exponential forgetting and a weak prior at the configuration, and kept non-negative.
//!
//! Two biases that made an earlier version of this fit read 0.4–0.8 of the truth are
//! removed by its callers: the residuals are taken about the attenuation-compensated
//! velocity, so the fit absorbs 3 degrees of freedom and no more, and the points are
//! selected at the scan's own noise level (doppler::static_points) with the variance the
//! clipping removes put back, so a low estimate cannot narrow its own selection.

use crate::models::{direction_covariance, PointNoise};
use nalgebra::{Matrix2, Vector2, Vector3};
use sensors::RadarPoint;

/// Forgetting per scan: a memory of about 1000 scans (about a minute at 15 Hz). The
/// noise is a property of the sensor; the memory only lets a wrong start be forgotten,
/// and a slow flight needs many scans to tell direction noise from Doppler noise.
const FORGETTING: f64 = 1.0 - 1.0 / 1000.0;

/// Weight of the prior (the configured noise), in static points: a few scans' worth, so
/// that data outweighs it within a second of rest (for `a`) or of motion (for `κ`).
const PRIOR_POINTS: f64 = 30.0;

/// Speed at which the prior on `κ` is weighted, m/s: a typical speed of a small drone. A
/// point's information on `κ` grows with the fourth power of the speed, so a slow flight
/// learns slowly (the simulated mission, 0.4 m/s on average, learns 1.3² for a true 2²).
/// A weaker prior (0.5 m/s) learnt the slow flight's 2² but overestimated a faster one
/// that never rested (1.5² to 2.3² for a true 1; tests/estimator_robustness.rs), where
/// something beyond first-order direction noise, not yet found, grows the residuals.
const PRIOR_SPEED: f64 = 1.0;

/// Largest accepted `κ`: angular noise twice the configured one. Beyond it the first-order
/// attenuation model no longer holds (`A` reaches about 0.5 along the narrow axis of a
/// ±15° field of view; the simulated mission at twice the defaults' noise drifts 3 %
/// even with its true noise: docs/montecarlo.md), and residuals that large are more
/// likely timing or vibration than direction noise: on the real TI recording, whose scan
/// stamps are tens of milliseconds off (docs/rio-models.md, "Radar time offset"), the
/// ratio ran to a cap of 3 and the height fell to −2.5 m (−1.1 m at this cap).
pub const MAX_DIRECTION_SCALE: f64 = 4.0;

/// The running fit of `E[r²] = a + κ c` over the scans.
#[derive(Clone, Debug, PartialEq)]
pub struct DopplerNoiseLevel {
    /// Normal equations of the scans (forgotten per scan).
    normal: Matrix2<f64>,
    rhs: Vector2<f64>,
    /// The prior's normal equations (never forgotten).
    prior_normal: Matrix2<f64>,
    prior_rhs: Vector2<f64>,
    estimate: Vector2<f64>,
}

/// One scan's static points, as the fit needs them: per point `(c, r²)`, (m/s)², with
/// `r²` corrected for the fit's 3 degrees of freedom and the variance the selection
/// clipped. Per point, not per scan: within one scan the points along the velocity
/// (`c ≈ 0`) measure `a` and those across it `κ`, so the two separate without a rest.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanResiduals {
    pub points: Vec<(f64, f64)>,
}

impl ScanResiduals {
    /// The residuals of the static `points` about the radar velocity `velocity` (radar
    /// frame; the scan's compensated fit), with the direction terms at the `configured`
    /// detection noise, `r²` times `n/(n − 3)` and over `kept_variance`. Points without a
    /// direction are skipped; None below 4 points.
    pub fn of(
        points: &[RadarPoint],
        velocity: &Vector3<f64>,
        configured: &PointNoise,
        kept_variance: f64,
    ) -> Option<Self> {
        let pairs: Vec<(f64, f64)> = points
            .iter()
            .filter_map(|p| {
                let sigma_u = direction_covariance(&p.position, configured).ok()?;
                let r = p.doppler + p.position.normalize().dot(velocity);
                Some(((velocity.transpose() * sigma_u * velocity)[(0, 0)], r * r))
            })
            .collect();
        let n = pairs.len();
        let factor = n as f64 / ((n as f64 - 3.0) * kept_variance);
        (n > 3).then(|| ScanResiduals { points: pairs.into_iter().map(|(c, r2)| (c, r2 * factor)).collect() })
    }
}

impl DopplerNoiseLevel {
    /// Starts at the configured Doppler σ (m/s) and `κ = 1`; `typical_direction_term` is
    /// `c` of a typical point at 1 m/s, (m/s)² (it scales the prior on `κ`).
    pub fn new(doppler_sigma: f64, typical_direction_term: f64) -> Self {
        let a0 = doppler_sigma * doppler_sigma;
        let c0 = typical_direction_term * PRIOR_SPEED * PRIOR_SPEED;
        // A point's r² has variance 2 (a + κ c)²: the prior weighs PRIOR_POINTS of them.
        let prior_normal =
            Matrix2::new(PRIOR_POINTS / (2.0 * a0 * a0), 0.0, 0.0, PRIOR_POINTS * c0 * c0 / (2.0 * (a0 + c0).powi(2)));
        let estimate = Vector2::new(a0, 1.0);
        DopplerNoiseLevel {
            normal: Matrix2::zeros(),
            rhs: Vector2::zeros(),
            prior_normal,
            prior_rhs: prior_normal * estimate,
            estimate,
        }
    }

    /// The Doppler noise variance `a`, (m/s)².
    pub fn doppler_variance(&self) -> f64 {
        self.estimate[0]
    }

    /// `κ`: the true angular variance over the configured one (0 for exact directions).
    pub fn direction_scale(&self) -> f64 {
        self.estimate[1]
    }

    /// Adds one scan and refits. Scans of fewer than 4 points, or non-finite or negative
    /// values, add nothing but the forgetting.
    pub fn observe(&mut self, scan: &ScanResiduals) {
        self.normal *= FORGETTING;
        self.rhs *= FORGETTING;
        let usable = scan.points.len() >= 4
            && scan.points.iter().all(|(c, r2)| c.is_finite() && r2.is_finite() && *c >= 0.0 && *r2 >= 0.0);
        if usable {
            // Var(r²) = 2 (a + κ c)² at the current fit (floored so that a noise-free
            // sensor's zero does not divide).
            let floor = 1e-12 * self.prior_scale();
            for &(c, r2) in &scan.points {
                let x = Vector2::new(1.0, c);
                let variance = self.estimate.dot(&x).max(floor);
                let weight = 1.0 / (2.0 * variance * variance);
                self.normal += x * x.transpose() * weight;
                self.rhs += x * (r2 * weight);
            }
        }
        self.estimate = self.solve();
    }

    fn prior_scale(&self) -> f64 {
        self.prior_rhs[0] / self.prior_normal[(0, 0)]
    }

    /// The non-negative least-squares solution of the data and prior equations.
    fn solve(&self) -> Vector2<f64> {
        let (m, b) = (self.normal + self.prior_normal, self.rhs + self.prior_rhs);
        let mut x = m.try_inverse().map_or(self.estimate, |inv| inv * b);
        // A negative component is clamped to zero and the other refitted alone.
        if x[0] < 0.0 {
            x = Vector2::new(0.0, (b[1] / m[(1, 1)]).max(0.0));
        } else if x[1] < 0.0 {
            x = Vector2::new((b[0] / m[(0, 0)]).max(0.0), 0.0);
        }
        x[1] = x[1].min(MAX_DIRECTION_SCALE);
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensors::trajectory::GaussianRng;

    /// A scan of `n` static points with Doppler variance `a` and direction terms `c` at
    /// angular scale `kappa`, with the sums a caller would give.
    fn scan(rng: &mut GaussianRng, n: usize, a: f64, kappa: f64, c: f64) -> ScanResiduals {
        // Points from along the velocity (c ≈ 0) to across it (2c).
        let points = (0..n)
            .map(|k| {
                let ck = 2.0 * c * k as f64 / n as f64;
                (ck, (a + kappa * ck) * rng.normal().powi(2))
            })
            .collect();
        ScanResiduals { points }
    }

    fn uniform(n: usize, c: f64, r2: f64) -> ScanResiduals {
        ScanResiduals { points: vec![(c, r2); n] }
    }

    #[test]
    fn rest_then_motion_recover_both_levels() {
        // Configured 0.05 m/s; truth 0.03 m/s and twice the configured angular variance.
        let (a, kappa, c1) = (0.03f64.powi(2), 2.0, 2e-3);
        let mut level = DopplerNoiseLevel::new(0.05, c1);
        let mut rng = GaussianRng::new(3);
        for _ in 0..45 {
            level.observe(&scan(&mut rng, 40, a, kappa, 1e-7));
        }
        assert!((level.doppler_variance().sqrt() - 0.03).abs() < 0.002, "{}", level.doppler_variance().sqrt());
        assert!((level.direction_scale() - 1.0).abs() < 0.05, "rest says nothing of κ: {}", level.direction_scale());
        for k in 0..300 {
            let speed2 = 0.2 + (k % 10) as f64 * 0.2;
            level.observe(&scan(&mut rng, 40, a, kappa, c1 * speed2));
        }
        assert!((level.direction_scale() - kappa).abs() < 0.15, "{}", level.direction_scale());
        assert!((level.doppler_variance().sqrt() - 0.03).abs() < 0.003);
    }

    #[test]
    fn exact_directions_give_no_direction_noise_and_stay_finite() {
        let mut level = DopplerNoiseLevel::new(0.05, 2e-3);
        for _ in 0..200 {
            level.observe(&uniform(30, 2e-3, 0.0));
        }
        assert!(level.direction_scale() < 0.01 && level.doppler_variance() < 1e-6);
        assert!(level.direction_scale() >= 0.0 && level.doppler_variance() >= 0.0);
    }

    #[test]
    fn unusable_scans_change_nothing_but_the_memory() {
        let mut level = DopplerNoiseLevel::new(0.05, 2e-3);
        let before = level.clone();
        level.observe(&uniform(3, 0.0, 1.0));
        level.observe(&uniform(30, 0.0, f64::NAN));
        assert_eq!(level.estimate, before.estimate);
        assert_eq!(level.normal, Matrix2::zeros());
    }

    #[test]
    fn residuals_far_beyond_direction_noise_are_capped() {
        let mut level = DopplerNoiseLevel::new(0.05, 2e-3);
        for _ in 0..300 {
            level.observe(&uniform(30, 2e-3, 1.0));
        }
        assert_eq!(level.direction_scale(), MAX_DIRECTION_SCALE);
    }
}
