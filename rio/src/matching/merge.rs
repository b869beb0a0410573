//! Detections too close to tell apart, merged into one before association.
//!
//! Some radars report several points per object, closer together than their own noise:
//! on the TI IWR6843AOP recording (docs/data.md) 60 % of the points have a neighbour in
//! the same scan within a squared Mahalanobis distance of 3 (the points' configured noise
//! summed), against 9 to 23 % on the simulated AWR1843-like flights. Each such pair makes
//! a trail's match ambiguous (matching/associate.rs), so on that radar the distance
//! updates all but stopped. Merging them first gives the association one detection per
//! object.
//!
//! Leader clustering, strongest point first: a point joins the first leader within
//! `within` of it, else leads a cluster of its own. A cluster therefore spans at most
//! about twice `within` around its leader: it cannot chain along a dense surface, as
//! single linkage would. A merged detection is its members' mean position and Doppler,
//! with their highest intensity.

use super::associate::inverse_quadratic_form;
use super::cells::Cells;
use crate::models::PointNoise;
use eskf::Result;
use nalgebra::{Matrix3, Vector3};
use sensors::RadarPoint;

/// Up to this many points, every leader is tried without a grid.
const DENSE_POINTS: usize = 64;

/// `points` with the clusters closer than `within` (squared Mahalanobis units, with both
/// points' covariances under `noise`) merged; `within ≤ 0` returns them unchanged. The
/// output keeps the leaders' order (strongest first, then by index).
pub fn merge_close_detections(points: &[RadarPoint], noise: &PointNoise, within: f64) -> Result<Vec<RadarPoint>> {
    if within.is_nan() || within <= 0.0 || points.len() < 2 {
        return Ok(points.to_vec());
    }
    let covariances: Vec<Matrix3<f64>> = points.iter().map(|p| noise.covariance(&p.position)).collect::<Result<_>>()?;
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| intensity(&points[b]).total_cmp(&intensity(&points[a])).then(a.cmp(&b)));
    let close = |i: usize, leader: usize| {
        let d = points[i].position - points[leader].position;
        let c = covariances[i] + covariances[leader];
        // dᵀ C⁻¹ d ≥ |d|² / tr C: most pairs are settled without a factorisation.
        d.norm_squared() < within * c.trace() && inverse_quadratic_form(&c, &d).is_some_and(|q| q < within)
    };
    let mut clusters: Vec<Vec<usize>> = Vec::new();
    let mut leaders = Leaders::new(points.len(), within, &covariances);
    for &i in &order {
        match leaders.first_close(&points[i].position, |leader| close(i, clusters[leader][0])) {
            Some(k) => clusters[k].push(i),
            None => {
                leaders.add(&points[i].position, clusters.len());
                clusters.push(vec![i]);
            }
        }
    }
    Ok(clusters.iter().map(|members| mean_point(points, members)).collect())
}

/// The clusters' leaders, searched in creation order: all of them for a few dozen points,
/// else through cubic cells that no pair within `within` can straddle by more than one
/// (side `√(within · 2 max tr Σ)`, as in matching::associate).
enum Leaders {
    All(usize),
    Grid(Cells),
}

impl Leaders {
    fn new(points: usize, within: f64, covariances: &[Matrix3<f64>]) -> Self {
        let max_trace = covariances.iter().map(Matrix3::trace).fold(0.0, f64::max);
        let h = (within * 2.0 * max_trace).sqrt();
        match points > DENSE_POINTS && h.is_finite() && h > 0.0 {
            true => Leaders::Grid(Cells::new(h)),
            false => Leaders::All(0),
        }
    }

    fn add(&mut self, p: &Vector3<f64>, cluster: usize) {
        match self {
            Leaders::All(n) => *n += 1,
            Leaders::Grid(cells) => cells.insert(p, cluster),
        }
    }

    /// The first cluster (lowest index) whose leader is `close`.
    fn first_close(&self, p: &Vector3<f64>, close: impl Fn(usize) -> bool) -> Option<usize> {
        match self {
            Leaders::All(n) => (0..*n).find(|&k| close(k)),
            Leaders::Grid(cells) => cells.near(p).filter(|&k| close(k)).min(),
        }
    }
}

fn intensity(p: &RadarPoint) -> f64 {
    p.intensity.unwrap_or(f64::NEG_INFINITY)
}

fn mean_point(points: &[RadarPoint], members: &[usize]) -> RadarPoint {
    let k = members.len() as f64;
    RadarPoint {
        position: members.iter().map(|&i| points[i].position).sum::<Vector3<f64>>() / k,
        doppler: members.iter().map(|&i| points[i].doppler).sum::<f64>() / k,
        intensity: members.iter().filter_map(|&i| points[i].intensity).reduce(f64::max),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::SphericalSigmas;

    fn noise() -> PointNoise {
        PointNoise::Spherical(SphericalSigmas {
            range: 0.05,
            azimuth: 1.5f64.to_radians(),
            elevation: 3f64.to_radians(),
        })
    }

    fn point(x: f64, y: f64, z: f64, intensity: f64) -> RadarPoint {
        RadarPoint { position: Vector3::new(x, y, z), doppler: x, intensity: Some(intensity) }
    }

    #[test]
    fn points_within_the_noise_become_their_mean_and_far_ones_stay() {
        // At 2 m the configured noise is about 5 cm in range and azimuth, 10 cm in elevation.
        let points = [point(2.0, 0.0, 0.0, 10.0), point(2.01, 0.01, 0.0, 20.0), point(2.0, 1.0, 0.0, 15.0)];
        let merged = merge_close_detections(&points, &noise(), 2.0).unwrap();
        assert_eq!(merged.len(), 2);
        // The strongest point leads: the merged pair comes first.
        assert!((merged[0].position - Vector3::new(2.005, 0.005, 0.0)).norm() < 1e-12);
        assert_eq!(merged[0].intensity, Some(20.0));
        assert!((merged[0].doppler - 2.005).abs() < 1e-12);
        assert_eq!(merged[1], points[2]);
        assert_eq!(merge_close_detections(&points, &noise(), 0.0).unwrap(), points.to_vec());
    }

    #[test]
    fn a_dense_line_does_not_chain_into_one_cluster() {
        // 50 points 2 cm apart along y at 3 m: each within the noise of its neighbours.
        let points: Vec<RadarPoint> = (0..50).map(|k| point(3.0, 0.02 * k as f64, 0.0, 1.0)).collect();
        let merged = merge_close_detections(&points, &noise(), 2.0).unwrap();
        assert!(merged.len() >= 5, "{} clusters", merged.len());
        for m in &merged {
            assert!(points.iter().any(|p| (p.position - m.position).norm() < 0.2));
        }
    }

    /// The same clusters as leader clustering that tries every leader in turn.
    #[test]
    fn the_grid_finds_what_every_leader_would() {
        let mut state = 11u64;
        let mut next = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (state >> 33) as f64 / (1u64 << 31) as f64
        };
        let within = 2.0;
        for _ in 0..200 {
            // Up to 150 points: both the dense path and the grid.
            let n = 2 + (next() * 150.0) as usize;
            let points: Vec<RadarPoint> =
                (0..n).map(|_| point(1.0 + next(), 0.3 * (next() - 0.5), 0.2 * (next() - 0.5), next())).collect();
            let merged = merge_close_detections(&points, &noise(), within).unwrap();
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&a, &b| intensity(&points[b]).total_cmp(&intensity(&points[a])).then(a.cmp(&b)));
            let mut clusters: Vec<Vec<usize>> = Vec::new();
            for &i in &order {
                let cov = |j: usize| noise().covariance(&points[j].position).unwrap();
                let close = |l: usize| {
                    let d = points[i].position - points[l].position;
                    d.dot(&(cov(i) + cov(l)).cholesky().unwrap().solve(&d)) < within
                };
                match clusters.iter().position(|c| close(c[0])) {
                    Some(k) => clusters[k].push(i),
                    None => clusters.push(vec![i]),
                }
            }
            let expected: Vec<RadarPoint> = clusters.iter().map(|c| mean_point(&points, c)).collect();
            assert_eq!(merged, expected);
        }
    }
}
