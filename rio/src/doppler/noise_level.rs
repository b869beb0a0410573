//! How noisy the radar really is, learnt from the Doppler residuals of its static points.
//!
//! The residual of a static point about the radar velocity the filter predicts for the
//! scan, `r = d + ũᵀ v̂`, is the Doppler noise, the direction noise seen at that speed,
//! and the prediction's own error (docs/rio-models.md, "Radar noise from the data"):
//!
//! ```text
//! E[r²] = a + κ c + ũᵀ P_v ũ,   c = v̂ᵀ Σ_u v̂   (Σ_u: the direction covariance of the configured angular sigmas)
//! ```
//!
//! `a` is the Doppler noise variance, `κ` the ratio of the true to the configured
//! angular variance and `P_v` the covariance of the prediction (known from the filter).
//! At rest `c ≈ 0` and the scans measure `a`; moving, they measure `κ`. Both are fitted
//! by weighted least squares over the static points (each point one equation
//! `r² − ũᵀ P_v ũ = a + κ c`, with the variance of a square as its weight), with
//! exponential forgetting and a weak prior at the configuration, and kept non-negative.
//!
//! The residuals are about the prediction and not about the scan's own fit: a fit of the
//! noisy directions absorbs the part of the direction noise that correlates with them
//! (errors-in-variables), a share that grows with `κ` itself, so residuals about the fit
//! read `κ` low by a factor that grows with the noise (2.5 for a true 4 on a simulated
//! flight at twice the default noise, with 0.85 for a true 1), and the low `κ` then
//! under-corrects the attenuation it exists to correct. The prediction is independent of
//! the scan. The points are selected at the scan's own noise level
//! (doppler::static_points), with the variance the clipping removes put back, so a low
//! estimate cannot narrow its own selection.

use crate::models::{direction_covariance, PointNoise};
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use sensors::RadarPoint;

/// Forgetting per scan: a memory of about 1000 scans (about a minute at 15 Hz). The
/// noise is a property of the sensor; the memory only lets a wrong start be forgotten,
/// and a slow flight needs many scans to tell direction noise from Doppler noise.
const FORGETTING: f64 = 1.0 - 1.0 / 1000.0;

/// Weight of the prior (the configured noise), in static points: a few scans' worth, so
/// that data outweighs it within a second of rest (for `a`) or of motion (for `κ`).
const PRIOR_POINTS: f64 = 30.0;

/// Speed at which the prior on `κ` is weighted, m/s. A point's information on `κ` grows
/// with the fourth power of the speed, so the prior decides how soon a slow flight trusts
/// what it learns, and the flight drifts on the configured attenuation until then. Over 12
/// seeds of the simulated mission (0.4 m/s on average) at 1×, 2× and 3× the sensor noise,
/// final drift 0.25, 0.97 and 3.6 % at 0.5 m/s; 0.24, 1.25 and 3.8 % at 0.7; 0.22, 1.94
/// and 4.2 % at 1.0 (`rio montecarlo --runs 12 --noise-scale 1,2,3`): the sooner learnt
/// level costs a little where the configuration was right and gains much where it was not.
const PRIOR_SPEED: f64 = 0.5;

/// Largest `κ` the attenuation models: angular noise twice the configured one. Beyond it
/// the first-order attenuation no longer holds (`A` reaches about 0.5 along the narrow
/// axis of a ±15° field of view, and 1 at three times the noise, where the scan no longer
/// measures that axis at all), and a relative error of `κ` moves the prediction along that
/// axis by `A/(1 − A)` times as much: with the cap at 9 the simulated mission at 3× the
/// noise drifts 1.3 % instead of 3.5 %, but at 2× 0.96 % instead of 0.86 %, its
/// calibration 2.1° off instead of 1.5° (docs/rio-models.md, "Radar noise from the data").
/// What is learnt beyond the cap is not dropped:
/// [`DopplerNoiseLevel::unmodelled_direction_share`] puts it into the Doppler update's
/// covariance.
pub const MAX_DIRECTION_SCALE: f64 = 4.0;

/// Largest `κ` the fit reports (angular noise ten times the configured): a bound for
/// numbers, far beyond any radar whose directions are still of use.
const MAX_LEARNT_SCALE: f64 = 100.0;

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

/// One static point's residual, as the fit needs it: `E[r2] = a + κ c + known`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointResidual {
    /// `c = v̂ᵀ Σ_u v̂` at the configured angular noise, (m/s)².
    pub c: f64,
    /// `r²` over the variance the selection kept, (m/s)².
    pub r2: f64,
    /// The part of `E[r2]` that is not the radar's: the prediction's `ũᵀ P_v ũ`, (m/s)².
    pub known: f64,
}

/// One scan's static points, as the fit needs them. Per point, not per scan: within one
/// scan the points along the velocity (`c ≈ 0`) measure `a` and those across it `κ`, so
/// the two separate without a rest.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanResiduals {
    pub points: Vec<PointResidual>,
}

impl ScanResiduals {
    /// The residuals of the static `points` about the predicted radar velocity `velocity`
    /// (radar frame) whose covariance is `covariance`, with the direction terms at the
    /// `configured` detection noise and `r²` over `kept_variance`. Points without a
    /// direction are skipped; None below 4 points, and None when every Doppler is exactly
    /// zero: a radar that reports Doppler bins (the TI mmWave demo does) reports exactly
    /// zero at rest, and the quantisation that is its noise when moving is not there to
    /// be measured (on the TI recording the Doppler σ then fit to 0, and its share of the
    /// residuals read as 2.3 times the configured angular noise).
    pub fn about_prediction(
        points: &[RadarPoint],
        velocity: &Vector3<f64>,
        covariance: &Matrix3<f64>,
        configured: &PointNoise,
        kept_variance: f64,
    ) -> Option<Self> {
        if points.iter().all(|p| p.doppler == 0.0) {
            return None;
        }
        let residuals: Vec<PointResidual> = points
            .iter()
            .filter_map(|p| {
                let sigma_u = direction_covariance(&p.position, configured).ok()?;
                let u = p.position.normalize();
                let r = p.doppler + u.dot(velocity);
                Some(PointResidual {
                    c: (velocity.transpose() * sigma_u * velocity)[(0, 0)],
                    r2: r * r / kept_variance,
                    known: (u.transpose() * covariance * u)[(0, 0)],
                })
            })
            .collect();
        (residuals.len() > 3).then_some(ScanResiduals { points: residuals })
    }
}

/// Largest ratio of a scan's mean squared residual about the prediction (its known part
/// removed) to that about the scan's own fit, for the scan to be learnt from. Within the
/// modelled range the fit absorbs at most about half of the direction noise (`A ≤ 0.5`,
/// [`MAX_DIRECTION_SCALE`]), so a ratio beyond 2 is a prediction error the filter's
/// covariance does not hold (extrinsics far off, a start the IMU model missed), which
/// would otherwise read as radar noise.
pub const MAX_PREDICTION_EXCESS: f64 = 2.0;

impl ScanResiduals {
    /// The ratio [`MAX_PREDICTION_EXCESS`] bounds: these residuals' mean `r² − known` over
    /// the mean squared residual of the same `points` about the scan's least-squares fit
    /// `fit`, corrected for its 3 degrees of freedom and `kept_variance`.
    pub fn excess_over_fit(&self, points: &[RadarPoint], fit: &Vector3<f64>, kept_variance: f64) -> f64 {
        let n = points.len() as f64;
        let about_fit: f64 = points.iter().map(|p| (p.doppler + p.position.normalize().dot(fit)).powi(2)).sum::<f64>()
            / ((n - 3.0) * kept_variance);
        let about_prediction = self.points.iter().map(|p| p.r2 - p.known).sum::<f64>() / self.points.len() as f64;
        about_prediction / about_fit.max(f64::MIN_POSITIVE)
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

    /// The same prior centred on `κ = kappa` instead of 1 (its weight unchanged): what the
    /// filter assumes of the angular noise before the radar has moved.
    pub fn starting_at_direction_scale(mut self, kappa: f64) -> Self {
        self.estimate[1] = kappa.clamp(0.0, MAX_LEARNT_SCALE);
        self.prior_rhs = self.prior_normal * self.estimate;
        self
    }

    /// The Doppler noise variance `a`, (m/s)².
    pub fn doppler_variance(&self) -> f64 {
        self.estimate[0]
    }

    /// `κ`: the true angular variance over the configured one (0 for exact directions), at
    /// most [`MAX_DIRECTION_SCALE`].
    pub fn direction_scale(&self) -> f64 {
        self.estimate[1].min(MAX_DIRECTION_SCALE)
    }

    /// How much of the learnt `κ` lies beyond [`MAX_DIRECTION_SCALE`], as a fraction of
    /// what is modelled: `(κ_learnt − κ)/κ` (0 below the cap). The attenuation beyond the
    /// cap is not modelled, so the Doppler update carries it as noise
    /// (models::EgoVelocityNoise::unmodelled_attenuation).
    pub fn unmodelled_direction_share(&self) -> f64 {
        (self.learnt_direction_scale() - MAX_DIRECTION_SCALE).max(0.0) / MAX_DIRECTION_SCALE
    }

    /// `κ` as learnt, beyond [`MAX_DIRECTION_SCALE`] too (what the radar shows, for reports).
    pub fn learnt_direction_scale(&self) -> f64 {
        self.estimate[1]
    }

    /// Adds one scan and refits. Scans of fewer than 4 points, or non-finite or negative
    /// values, add nothing but the forgetting.
    pub fn observe(&mut self, scan: &ScanResiduals) {
        self.normal *= FORGETTING;
        self.rhs *= FORGETTING;
        let valid = |p: &PointResidual| [p.c, p.r2, p.known].iter().all(|x| x.is_finite() && *x >= 0.0);
        if scan.points.len() >= 4 && scan.points.iter().all(valid) {
            // Var(r²) = 2 (a + κ c + known)² at the current fit (floored so that a
            // noise-free sensor's zero does not divide).
            let floor = 1e-12 * self.prior_scale();
            for p in &scan.points {
                let x = Vector2::new(1.0, p.c);
                let variance = (self.estimate.dot(&x) + p.known).max(floor);
                let weight = 1.0 / (2.0 * variance * variance);
                self.normal += x * x.transpose() * weight;
                self.rhs += x * ((p.r2 - p.known) * weight);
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
        x[1] = x[1].min(MAX_LEARNT_SCALE);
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
                PointResidual { c: ck, r2: (a + kappa * ck) * rng.normal().powi(2), known: 0.0 }
            })
            .collect();
        ScanResiduals { points }
    }

    fn uniform(n: usize, c: f64, r2: f64) -> ScanResiduals {
        ScanResiduals { points: vec![PointResidual { c, r2, known: 0.0 }; n] }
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
    fn a_prior_started_high_holds_at_rest_and_comes_down_when_moving() {
        let (a, kappa, c1) = (0.03f64.powi(2), 1.0, 2e-3);
        let mut level = DopplerNoiseLevel::new(0.05, c1).starting_at_direction_scale(MAX_DIRECTION_SCALE);
        let mut rng = GaussianRng::new(5);
        for _ in 0..45 {
            level.observe(&scan(&mut rng, 40, a, kappa, 1e-7));
        }
        assert!((level.direction_scale() - MAX_DIRECTION_SCALE).abs() < 0.2, "{}", level.direction_scale());
        for k in 0..300 {
            let speed2 = 0.2 + (k % 10) as f64 * 0.2;
            level.observe(&scan(&mut rng, 40, a, kappa, c1 * speed2));
        }
        assert!((level.direction_scale() - kappa).abs() < 0.15, "{}", level.direction_scale());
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
    fn the_predictions_own_uncertainty_is_not_taken_for_radar_noise() {
        // Residuals whose variance is a + κ c + known, with known the prediction's share.
        let (a, kappa, c1, known) = (0.03f64.powi(2), 2.0, 2e-3, 0.02f64.powi(2));
        let mut level = DopplerNoiseLevel::new(0.05, c1);
        let mut rng = GaussianRng::new(5);
        for k in 0..400 {
            let mut scan = scan(&mut rng, 40, a, kappa, c1 * (0.2 + (k % 10) as f64 * 0.2));
            for p in &mut scan.points {
                p.r2 += known * rng.normal().powi(2);
                p.known = known;
            }
            level.observe(&scan);
        }
        assert!((level.doppler_variance().sqrt() / 0.03 - 1.0).abs() < 0.05, "{}", level.doppler_variance().sqrt());
        assert!((level.direction_scale() / kappa - 1.0).abs() < 0.1, "{}", level.direction_scale());
    }

    #[test]
    fn about_prediction_adds_the_predictions_variance_and_undoes_the_clip() {
        let noise = PointNoise::Isotropic { sigma: 0.05 };
        let points: Vec<RadarPoint> = [(2.0, 0.0, 0.0), (0.0, 3.0, 0.0), (0.0, 0.0, 4.0), (1.0, 1.0, 1.0)]
            .iter()
            .map(|&(x, y, z)| RadarPoint { position: Vector3::new(x, y, z), doppler: 0.1, intensity: None })
            .collect();
        let v = Vector3::new(0.5, 0.0, 0.0);
        let covariance = Matrix3::from_diagonal(&Vector3::new(1e-4, 2e-4, 3e-4));
        let scan = ScanResiduals::about_prediction(&points, &v, &covariance, &noise, 0.5).unwrap();
        let first = scan.points[0];
        // Along x: r = 0.1 + 0.5, no direction term along the velocity, known = P_xx.
        assert!((first.r2 - 0.36 / 0.5).abs() < 1e-12 && first.c.abs() < 1e-12 && (first.known - 1e-4).abs() < 1e-15);
        let across = scan.points[1];
        assert!((across.r2 - 0.01 / 0.5).abs() < 1e-12 && (across.known - 2e-4).abs() < 1e-15);
        assert!((across.c - 0.25 * (0.05f64 / 3.0).powi(2)).abs() < 1e-12, "{}", across.c);
        assert!(ScanResiduals::about_prediction(&points[..3], &v, &covariance, &noise, 1.0).is_none());
        let binned_at_rest: Vec<RadarPoint> = points.iter().map(|p| RadarPoint { doppler: 0.0, ..*p }).collect();
        assert!(ScanResiduals::about_prediction(&binned_at_rest, &Vector3::zeros(), &covariance, &noise, 1.0).is_none());
        let one_bin_off = [&binned_at_rest[..3], &points[3..]].concat();
        assert!(ScanResiduals::about_prediction(&one_bin_off, &Vector3::zeros(), &covariance, &noise, 1.0).is_some());
    }

    #[test]
    fn residuals_far_beyond_direction_noise_are_capped() {
        let mut level = DopplerNoiseLevel::new(0.05, 2e-3);
        for _ in 0..300 {
            level.observe(&uniform(30, 2e-3, 1.0));
        }
        assert_eq!(level.direction_scale(), MAX_DIRECTION_SCALE);
        assert!(
            level.unmodelled_direction_share() > 1.0,
            "the rest is reported: {}",
            level.unmodelled_direction_share()
        );
    }
}
