//! How noisy the detections' directions really are, learnt from the Doppler residuals.
//!
//! The bias-compensated Doppler update (models::EgoVelocity) removes the attenuation that
//! direction noise causes, by the amount the configured angular sigmas predict. A radar
//! whose directions are less noisy than configured (a better antenna array, a simulator
//! with the noise off) would then be over-corrected. The residual of a static point about
//! its scan's least-squares radar velocity `v̂`, `r = d + ũᵀ v̂`, has the variance
//!
//! ```text
//! E[r²] ≈ (1 − 3/n) (a + κ g),   g = v̂ᵀ Σ_u v̂   (Σ_u from the configured angular sigmas)
//! ```
//!
//! over a scan of `n` points, where `a` is the Doppler noise variance and `κ` the ratio of
//! the true to the configured angular variance. (Residuals about the filter's prediction
//! would also carry its velocity error, which grows with speed as `g` does and would read
//! as direction noise.) `κ` is fitted by least squares
//! over the recent scans' inliers (exponential forgetting), with a prior pulling it to 1
//! (the configuration) that a few hundred informative points outweigh, and clamped to
//! `[0, MAX_SCALE]`. The compensation then uses `κ Σ_u`.

use crate::models::{direction_covariance, PointNoise};
use nalgebra::Vector3;

/// Largest accepted ratio of true to configured angular variance: beyond it the
/// configuration is wrong by more than the fit should repair.
pub const MAX_SCALE: f64 = 2.0;

/// Floor of the Doppler variance in the outlier test, (m/s)²: a noise-free simulation
/// fits a ≈ 0, where every rounding error would be an outlier.
const MIN_DOPPLER_VARIANCE: f64 = 1e-4;

/// Forgetting per scan (a memory of about 300 scans, 20 s at 15 Hz).
const FORGETTING: f64 = 0.9967;

/// Weight of the prior κ = 1, in points of typical information (g ≈ 5e-4 m²/s²: about 1 m/s across 3° of direction noise, a fifth of it on average).
const PRIOR_POINTS: f64 = 30.0;
const TYPICAL_G: f64 = 5e-4;

/// The running fit of `E[r²] = a + κ g`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DirectionNoiseScale {
    /// Sums of w, w g, w g², w r², w g r² (forgotten per scan).
    n: f64,
    g: f64,
    gg: f64,
    r: f64,
    gr: f64,
}

impl DirectionNoiseScale {
    /// Adds one scan: its static points and their least-squares radar velocity `fit`
    /// (radar frame), with the configured detection noise.
    /// Residuals beyond three standard deviations of the current fit (ghost points that
    /// RANSAC let through) are left out.
    pub fn observe_fit(
        &mut self,
        points: &[sensors::RadarPoint],
        fit: &Vector3<f64>,
        configured: &PointNoise,
        doppler_sigma: f64,
    ) {
        let n = points.len() as f64;
        if n <= 3.0 {
            return self.observe(std::iter::empty());
        }
        let dof = n / (n - 3.0);
        let (a, kappa) = self.fit().unwrap_or((doppler_sigma * doppler_sigma, 1.0));
        let pairs: Vec<(f64, f64)> = points
            .iter()
            .filter_map(|p| {
                let sigma_u = direction_covariance(&p.position, configured).ok()?;
                let r = p.doppler + p.position.normalize().dot(fit);
                let g = (fit.transpose() * sigma_u * fit)[(0, 0)];
                (r * r <= 9.0 * (a.max(MIN_DOPPLER_VARIANCE) + kappa * g)).then_some((g, r * r * dof))
            })
            .collect();
        self.observe(pairs);
    }

    /// Adds one scan's inliers: pairs `(g, r²)`. Non-finite pairs are ignored.
    pub fn observe(&mut self, pairs: impl IntoIterator<Item = (f64, f64)>) {
        for s in [&mut self.n, &mut self.g, &mut self.gg, &mut self.r, &mut self.gr] {
            *s *= FORGETTING;
        }
        for (g, r2) in pairs {
            if g.is_finite() && r2.is_finite() && g >= 0.0 {
                self.n += 1.0;
                self.g += g;
                self.gg += g * g;
                self.r += r2;
                self.gr += g * r2;
            }
        }
    }

    /// The points whose squared residual about `fit` lies within `gate` (a chi-squared
    /// quantile of one degree of freedom) times its learnt variance `a + κ g`: the
    /// per-point test that the compressed Doppler update cannot make itself. Before
    /// enough data the configured Doppler noise and `κ = 1` are used.
    pub fn screen(
        &self,
        points: &[sensors::RadarPoint],
        fit: &Vector3<f64>,
        configured: &PointNoise,
        doppler_sigma: f64,
        gate: f64,
    ) -> Vec<sensors::RadarPoint> {
        let (a, kappa) = self.fit().unwrap_or((doppler_sigma * doppler_sigma, 1.0));
        points
            .iter()
            .filter(|p| {
                let Ok(sigma_u) = direction_covariance(&p.position, configured) else { return false };
                let r = p.doppler + p.position.normalize().dot(fit);
                let g = (fit.transpose() * sigma_u * fit)[(0, 0)];
                r * r <= gate * (a.max(MIN_DOPPLER_VARIANCE) + kappa * g)
            })
            .copied()
            .collect()
    }

    /// `κ`, the ratio of the true to the configured angular variance, in `[0, MAX_SCALE]`.
    pub fn scale(&self) -> f64 {
        self.fit().map_or(1.0, |(_, kappa)| kappa)
    }

    /// `(a, κ)` of the current fit, `κ` clamped; None before enough data.
    fn fit(&self) -> Option<(f64, f64)> {
        // Normal equations of min Σ (r² − a − κ g)² + λ (κ − 1)², λ = PRIOR_POINTS · TYPICAL_G².
        let lambda = PRIOR_POINTS * TYPICAL_G * TYPICAL_G;
        if self.n < 3.0 {
            return None;
        }
        let (m11, m12, m22) = (self.n, self.g, self.gg + lambda);
        let (b1, b2) = (self.r, self.gr + lambda);
        let det = m11 * m22 - m12 * m12;
        if !(det.is_finite() && det > 0.0) {
            return None;
        }
        let kappa = (m11 * b2 - m12 * b1) / det;
        if !kappa.is_finite() {
            return None;
        }
        let kappa = kappa.clamp(0.0, MAX_SCALE);
        // The Doppler variance given the clamped κ.
        let a = ((self.r - kappa * self.g) / self.n).max(0.0);
        Some((a, kappa))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residuals drawn as a + κ g with a Gaussian spread, g over a typical range.
    fn feed(est: &mut DirectionNoiseScale, kappa: f64, scans: usize) {
        let mut rng = sensors::trajectory::GaussianRng::new(3);
        for _ in 0..scans {
            let pairs: Vec<(f64, f64)> = (0..30)
                .map(|_| {
                    let g = 0.006 * rng.uniform();
                    let r = (0.002 + kappa * g).sqrt() * rng.normal();
                    (g, r * r)
                })
                .collect();
            est.observe(pairs);
        }
    }

    #[test]
    fn learns_the_true_ratio() {
        for kappa in [0.0, 0.5, 1.0, 1.5] {
            let mut est = DirectionNoiseScale::default();
            feed(&mut est, kappa, 600);
            assert!((est.scale() - kappa).abs() < 0.2, "κ {kappa}: estimated {}", est.scale());
        }
    }

    #[test]
    fn starts_at_the_configuration_and_stays_in_range() {
        let est = DirectionNoiseScale::default();
        assert_eq!(est.scale(), 1.0);
        let mut est = DirectionNoiseScale::default();
        feed(&mut est, 10.0, 600);
        assert_eq!(est.scale(), MAX_SCALE);
        let mut est = DirectionNoiseScale::default();
        est.observe([(f64::NAN, 1.0), (0.001, f64::INFINITY)]);
        assert_eq!(est.scale(), 1.0);
    }

    #[test]
    fn screening_drops_a_ghost_once_the_noise_is_learnt() {
        use crate::models::{PointNoise, SphericalSigmas};
        use sensors::RadarPoint;
        let noise = PointNoise::Spherical(SphericalSigmas { range: 0.05, azimuth: 0.026, elevation: 0.052 });
        let v = Vector3::new(1.0, 0.2, 0.3);
        let exact = |az: f64, el: f64, extra: f64| {
            let u = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
            RadarPoint { position: u * 3.0, doppler: -u.dot(&v) + extra, intensity: None }
        };
        let mut points: Vec<RadarPoint> =
            (0..30).map(|k| exact(-1.0 + k as f64 / 15.0, 0.25 * ((k % 5) as f64 - 2.0) / 2.0, 0.0)).collect();
        points.push(exact(0.3, 0.1, 0.12)); // a ghost 0.12 m/s off: inside RANSAC's 0.15
        let mut est = DirectionNoiseScale::default();
        // With the configured 0.05 m/s Doppler noise the ghost passes the 0.99 gate.
        assert_eq!(est.screen(&points, &v, &noise, 0.05, 6.63).len(), 31);
        // Noise-free scans teach a ≈ 0 and κ ≈ 0; then it is rejected.
        for _ in 0..200 {
            est.observe_fit(&points[..30], &v, &noise, 0.05);
        }
        assert!(est.scale() < 0.05, "κ {}", est.scale());
        let kept = est.screen(&points, &v, &noise, 0.05, 6.63);
        assert_eq!(kept.len(), 30);
        assert!(kept.iter().all(|p| p.doppler != points[30].doppler));
    }
}
