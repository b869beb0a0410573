//! The per-point test of the bias-compensated Doppler update.
//!
//! One compressed update (models::EgoVelocity) gates the scan's velocity as a whole and
//! cannot reject a single ghost point that RANSAC let through (its threshold, about three
//! standard deviations of the Doppler noise, admits ghosts whose Doppler happens to be
//! close). So before compressing, every point is tested on its own: the residual of a
//! static point about its scan's least-squares radar velocity `v̂`, `r = d + ũᵀ v̂`, has
//! the variance
//!
//! ```text
//! E[r²] ≈ σ_d² + v̂ᵀ Σ_u v̂      (Σ_u: the direction covariance, models::direction_covariance)
//! ```
//!
//! the Doppler noise plus what the direction noise adds at this speed; a point with
//! `r² > gate · E[r²]` is left out.

use crate::models::{direction_covariance, PointNoise};
use nalgebra::Vector3;
use sensors::RadarPoint;

/// The points of `points` whose squared residual about `fit` (the scan's least-squares
/// radar velocity, radar frame) lies within `gate` (a chi-squared quantile of one degree
/// of freedom) times its variance, given the Doppler noise `doppler_sigma` and the
/// detection noise `noise`. Points whose direction is undefined are left out.
pub fn screen(
    points: &[RadarPoint],
    fit: &Vector3<f64>,
    noise: &PointNoise,
    doppler_sigma: f64,
    gate: f64,
) -> Vec<RadarPoint> {
    points
        .iter()
        .filter(|p| {
            let Ok(sigma_u) = direction_covariance(&p.position, noise) else { return false };
            let r = p.doppler + p.position.normalize().dot(fit);
            let variance = doppler_sigma * doppler_sigma + (fit.transpose() * sigma_u * fit)[(0, 0)];
            r * r <= gate * variance
        })
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::SphericalSigmas;

    fn exact(v: &Vector3<f64>, az: f64, el: f64, extra: f64) -> RadarPoint {
        let u = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        RadarPoint { position: u * 3.0, doppler: -u.dot(v) + extra, intensity: None }
    }

    #[test]
    fn a_ghost_inside_ransac_is_rejected_and_static_points_are_kept() {
        let noise = PointNoise::Spherical(SphericalSigmas { range: 0.05, azimuth: 0.026, elevation: 0.052 });
        let v = Vector3::new(1.0, 0.2, 0.3);
        let mut points: Vec<RadarPoint> =
            (0..30).map(|k| exact(&v, -1.0 + k as f64 / 15.0, 0.25 * ((k % 5) as f64 - 2.0) / 2.0, 0.0)).collect();
        // 0.12 m/s off: inside RANSAC's 0.15 m/s, beyond 2.6 sigma of 0.04 m/s Doppler noise.
        points.push(exact(&v, 0.3, 0.1, 0.12));
        let kept = screen(&points, &v, &noise, 0.04, 6.63);
        assert_eq!(kept.len(), 30);
        assert!(kept.iter().all(|p| p.doppler != points[30].doppler));
        // With a noisier Doppler configured the same point is plausible.
        assert_eq!(screen(&points, &v, &noise, 0.1, 6.63).len(), 31);
    }

    #[test]
    fn direction_noise_widens_the_test_with_speed() {
        // A point 0.1 m/s off at 0.03 m/s Doppler noise: rejected at rest, where only the
        // Doppler noise counts, kept at 5 m/s across its direction, where 3° of direction
        // noise adds about 0.26 m/s.
        let noise = PointNoise::Spherical(SphericalSigmas { range: 0.05, azimuth: 0.052, elevation: 0.052 });
        let slow = Vector3::new(0.01, 0.0, 0.0);
        let fast = Vector3::new(0.0, 5.0, 0.0);
        assert!(screen(&[exact(&slow, 0.0, 0.0, 0.1)], &slow, &noise, 0.03, 6.63).is_empty());
        assert_eq!(screen(&[exact(&fast, 0.0, 0.0, 0.1)], &fast, &noise, 0.03, 6.63).len(), 1);
    }
}
