//! The static points of a scan, selected at the scan's own noise level.
//!
//! RANSAC (doppler::ransac) finds the consensus with a fixed band, `±inlier_threshold_m_s`. A
//! radar noisier than that band, or a fast flight whose direction noise widens every
//! residual, loses good points to it; a cleaner one lets ghosts in. So RANSAC's consensus
//! only seeds the selection. Each point's residual about the least-squares velocity,
//! `r_i = d_i + ũ_iᵀ v`, is standardised by its predicted spread `s_i` (the Doppler noise
//! plus the direction noise at this velocity, as the noise model weights it), and the
//! scale of the standardised residuals is measured from the scan itself by iterated
//! clipping: start from the median absolute residual of all points (robust to half of
//! them being clutter), keep `|r_i| ≤ g ŝ s_i`, re-estimate `ŝ` from the kept points with
//! the variance the clip removed put back, refit, repeat until the selection settles.
//! For Gaussian residuals with clutter spread wider than the band this converges to the
//! true scale, wherever the configuration put it.

use nalgebra::{Matrix3, Vector3};
use sensors::RadarPoint;

/// Iterations of clip, re-scale, refit (the selection usually settles in two or three).
const MAX_ITERATIONS: usize = 8;

/// Median of |N(0, 1)|: the MAD-to-σ factor is its inverse.
const MEDIAN_ABS_NORMAL: f64 = 0.674_489_750_196_081_7;

/// A scan's static points and what the selection measured.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticSelection {
    /// Indices into the scan's points, ascending.
    pub indices: Vec<usize>,
    /// The least-squares radar velocity of the selected points (weighted by `1/s_i²`), m/s.
    pub velocity: Vector3<f64>,
    /// `ŝ`: the spread of the standardised residuals (1 when the noise model is right).
    pub scale: f64,
}

/// The variance of a standard normal variable kept within `±g`, as a fraction of 1:
/// `1 − 2 g φ(g) / (2Φ(g) − 1)` (0.925 at g = 2.576, the 99 % band).
pub fn clipped_variance(g: f64) -> f64 {
    let phi = (-0.5 * g * g).exp() / (2.0 * std::f64::consts::PI).sqrt();
    // P(|Z| ≤ g) = P(Z² ≤ g²), a χ²(1) probability.
    let inside = eskf::chi2::cdf(g * g, 1);
    (1.0 - 2.0 * g * phi / inside).max(1e-6)
}

/// Selects the static points of `points`, seeded by `seed` (RANSAC's inliers, at least
/// `min_points`). `spread(point, v)` is a point's predicted residual σ at the velocity
/// `v` (radar frame; positive). `g` is the half-width of the band in spreads
/// (e.g. 2.576 for 99 %). None when fewer than `min_points` points remain or their
/// directions do not fix a velocity.
pub fn select_static(
    points: &[RadarPoint],
    seed: &[usize],
    spread: &dyn Fn(&RadarPoint, &Vector3<f64>) -> f64,
    g: f64,
    min_points: usize,
) -> Option<StaticSelection> {
    let min_points = min_points.max(4);
    let mut selected = seed.to_vec();
    let mut velocity = weighted_fit(points, &selected, None)?;
    let mut standardised = standardise(points, &velocity, spread);
    let mut scale = median_abs(standardised.iter().filter_map(|t| *t))? / MEDIAN_ABS_NORMAL;
    let kept_variance = clipped_variance(g);
    for _ in 0..MAX_ITERATIONS {
        let next: Vec<usize> =
            (0..points.len()).filter(|&i| standardised[i].is_some_and(|t| t.abs() <= g * scale)).collect();
        if next.len() < min_points {
            break;
        }
        let settled = next == selected;
        selected = next;
        let weights: Vec<f64> = selected.iter().map(|&i| spread(&points[i], &velocity).powi(-2)).collect();
        velocity = weighted_fit(points, &selected, Some(&weights))?;
        standardised = standardise(points, &velocity, spread);
        let n = selected.len() as f64;
        let sum: f64 = selected.iter().filter_map(|&i| standardised[i]).map(|t| t * t).sum();
        scale = (sum / ((n - 3.0) * kept_variance)).sqrt();
        if settled {
            break;
        }
    }
    (selected.len() >= min_points && scale.is_finite()).then_some(StaticSelection {
        indices: selected,
        velocity,
        scale,
    })
}

/// The indices of the points of `points` whose standardised residual at the static
/// velocity `velocity` lies within `±band` (the selection's `g · ŝ`): the static scene's
/// detections among points the selection did not see, such as those beyond an angle gate.
pub fn agreeing(
    points: &[RadarPoint],
    velocity: &Vector3<f64>,
    spread: &dyn Fn(&RadarPoint, &Vector3<f64>) -> f64,
    band: f64,
) -> Vec<usize> {
    let standardised = standardise(points, velocity, spread);
    (0..points.len()).filter(|&i| standardised[i].is_some_and(|t| t.abs() <= band)).collect()
}

/// `r_i / s_i` of every point (None where the direction or the spread is undefined).
fn standardise(
    points: &[RadarPoint],
    velocity: &Vector3<f64>,
    spread: &dyn Fn(&RadarPoint, &Vector3<f64>) -> f64,
) -> Vec<Option<f64>> {
    points
        .iter()
        .map(|p| {
            let range = p.position.norm();
            let s = spread(p, velocity);
            let usable = range > 0.0 && range.is_finite() && p.doppler.is_finite() && s > 0.0 && s.is_finite();
            usable.then(|| (p.doppler + p.position.dot(velocity) / range) / s)
        })
        .collect()
}

/// The weighted least-squares velocity of `d_i = −u_iᵀ v` over `selected`.
fn weighted_fit(points: &[RadarPoint], selected: &[usize], weights: Option<&[f64]>) -> Option<Vector3<f64>> {
    let (mut normal, mut rhs) = (Matrix3::zeros(), Vector3::zeros());
    for (k, &i) in selected.iter().enumerate() {
        let p = &points[i];
        let range = p.position.norm();
        if !(range > 0.0 && range.is_finite() && p.doppler.is_finite()) {
            continue;
        }
        let u = p.position / range;
        let w = weights.map_or(1.0, |w| w[k]);
        normal += u * u.transpose() * w;
        rhs -= u * (p.doppler * w);
    }
    let v = normal.cholesky()?.solve(&rhs);
    v.iter().all(|x| x.is_finite()).then_some(v)
}

fn median_abs(values: impl Iterator<Item = f64>) -> Option<f64> {
    let mut abs: Vec<f64> = values.map(f64::abs).collect();
    if abs.is_empty() {
        return None;
    }
    abs.sort_by(f64::total_cmp);
    Some(abs[abs.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensors::trajectory::GaussianRng;

    /// A scan: `n` static points with residual σ `sigma`, and `ghosts` clutter points
    /// with Dopplers uniform in ±2 m/s.
    fn scan(v: &Vector3<f64>, n: usize, sigma: f64, ghosts: usize, seed: u64) -> Vec<RadarPoint> {
        let mut rng = GaussianRng::new(seed);
        (0..n + ghosts)
            .map(|k| {
                let (az, el) = (rng.uniform() * 2.0 - 1.0, (rng.uniform() * 2.0 - 1.0) * 0.4);
                let u = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                let doppler = if k < n { -u.dot(v) + sigma * rng.normal() } else { 4.0 * rng.uniform() - 2.0 };
                RadarPoint { position: u * (1.0 + 5.0 * rng.uniform()), doppler, intensity: None }
            })
            .collect()
    }

    #[test]
    fn the_clipped_variance_of_the_99_percent_band() {
        assert!((clipped_variance(2.575_829) - 0.9248).abs() < 1e-3);
        assert!((clipped_variance(10.0) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn a_band_too_narrow_for_the_noise_widens_to_it() {
        // σ 0.2 m/s of residuals, a seed of the points inside ±0.15 m/s (RANSAC's band),
        // predicted spread 0.05 m/s: the scale comes out near 4 and nearly all static points return.
        let v = Vector3::new(1.2, -0.3, 0.4);
        let points = scan(&v, 80, 0.2, 20, 1);
        let seed: Vec<usize> =
            (0..80).filter(|&i| (points[i].doppler + points[i].position.normalize().dot(&v)).abs() < 0.15).collect();
        let s = select_static(&points, &seed, &|_, _| 0.05, 2.576, 6).unwrap();
        assert!((s.scale - 4.0).abs() < 0.6, "scale {}", s.scale);
        let statics = s.indices.iter().filter(|&&i| i < 80).count();
        assert!(statics >= 76, "{statics} of 80 static points kept (seed {})", seed.len());
        assert!(s.indices.len() - statics <= 4, "{} ghosts kept", s.indices.len() - statics);
        // As good as the fit of the static points alone (their own noise makes both miss v).
        let oracle = weighted_fit(&points, &(0..80).collect::<Vec<_>>(), None).unwrap();
        assert!((s.velocity - oracle).norm() < 0.05, "{:?} vs {oracle:?}", s.velocity);
    }

    #[test]
    fn exact_dopplers_keep_every_static_point_and_no_ghost() {
        let v = Vector3::new(0.8, 0.1, -0.2);
        let points = scan(&v, 40, 0.0, 10, 2);
        let s = select_static(&points, &(0..40).collect::<Vec<_>>(), &|_, _| 0.05, 2.576, 6).unwrap();
        assert_eq!(s.indices, (0..40).collect::<Vec<_>>());
        assert!((s.velocity - v).norm() < 1e-9 && s.scale < 1e-6);
    }

    #[test]
    fn the_points_agreeing_with_a_static_velocity_are_the_static_ones() {
        let v = Vector3::new(0.9, -0.2, 0.3);
        let points = scan(&v, 60, 0.05, 40, 4);
        let agree = agreeing(&points, &v, &|_, _| 0.05, 2.576);
        let statics = agree.iter().filter(|&&i| i < 60).count();
        assert!(statics >= 57, "{statics} of 60 static points agree");
        // Ghosts uniform in ±2 m/s fall in the ±0.13 m/s band about 7 % of the time.
        assert!(agree.len() - statics <= 6, "{} ghosts agree", agree.len() - statics);
        assert!(agreeing(&points, &v, &|_, _| f64::NAN, 2.576).is_empty());
    }

    #[test]
    fn too_few_points_or_no_geometry_give_none() {
        let v = Vector3::new(1.0, 0.0, 0.0);
        let points = scan(&v, 3, 0.05, 0, 3);
        assert!(select_static(&points, &[0, 1, 2], &|_, _| 0.05, 2.576, 6).is_none());
        let line: Vec<RadarPoint> = (1..10)
            .map(|k| RadarPoint { position: Vector3::new(k as f64, 0.0, 0.0), doppler: -1.0, intensity: None })
            .collect();
        assert!(select_static(&line, &(0..9).collect::<Vec<_>>(), &|_, _| 0.05, 2.576, 6).is_none());
    }
}
