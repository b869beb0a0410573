//! Normalised estimation error squared (paper eq. 9), for position and orientation.
//!
//! Per sample `ε = x̃ᵀ P⁻¹ x̃` with the 3x3 covariance the estimator reported. Position error
//! `x̃ = p_est − p_gt` (world frame); orientation error `x̃ = Log(R_gtᵀ R_est)` = `R_est ⊟ R_gt`,
//! the right (body-frame) perturbation the filter's covariance is expressed in
//! (docs/conventions.md). No alignment is applied: aligning would remove error the
//! covariance is meant to cover. A consistent estimator has mean ε ≈ 3 and ≈ 95 % of samples
//! inside the two-sided 95 % χ²(3) bounds [0.2158, 9.3484].

use eskf::so3;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
pub use sensors::PoseCovariance;
use serde::Serialize;

/// Summary of NEES samples against the two-sided χ² bounds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct NeesStats {
    pub mean: f64,
    /// Share (0..1) of samples inside `bounds`.
    pub in_bounds: f64,
    pub bounds: [f64; 2],
    pub samples: usize,
}

/// `x̃ᵀ P⁻¹ x̃` via Cholesky; `None` if `p` is not symmetric positive definite.
pub fn nees(error: &Vector3<f64>, p: &Matrix3<f64>) -> Option<f64> {
    let asym = (p - p.transpose()).abs().max();
    if !p.iter().all(|x| x.is_finite()) || asym > 1e-9 * p.abs().max().max(f64::MIN_POSITIVE) {
        return None;
    }
    let chol = p.cholesky()?;
    Some(error.dot(&chol.solve(error)))
}

/// Orientation error `R_est ⊟ R_gt = Log(R_gtᵀ R_est)`.
pub fn orientation_error(estimate: &UnitQuaternion<f64>, truth: &UnitQuaternion<f64>) -> Vector3<f64> {
    so3::log(&(truth.inverse() * estimate))
}

/// Two-sided bounds at `confidence` for `dof` degrees of freedom.
pub fn chi2_bounds(confidence: f64, dof: usize) -> [f64; 2] {
    let tail = (1.0 - confidence) / 2.0;
    [eskf::chi2::quantile(tail, dof), eskf::chi2::quantile(1.0 - tail, dof)]
}

/// Mean and in-bounds share; `None` for no samples.
pub fn summarize(samples: &[f64], bounds: [f64; 2]) -> Option<NeesStats> {
    if samples.is_empty() {
        return None;
    }
    let n = samples.len() as f64;
    let inside = samples.iter().filter(|&&e| e >= bounds[0] && e <= bounds[1]).count();
    Some(NeesStats {
        mean: samples.iter().sum::<f64>() / n,
        in_bounds: inside as f64 / n,
        bounds,
        samples: samples.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_the_95_percent_chi2_3_quantiles() {
        let [lo, hi] = chi2_bounds(0.95, 3);
        assert!((lo - 0.2158).abs() < 1e-4 && (hi - 9.3484).abs() < 1e-4);
    }

    #[test]
    fn nees_of_a_full_covariance_and_bad_covariances() {
        let p = Matrix3::new(4.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0);
        let e = Vector3::new(1.0, 2.0, 3.0);
        let expect = e.dot(&(p.try_inverse().unwrap() * e));
        assert!((nees(&e, &p).unwrap() - expect).abs() < 1e-12);
        assert!(nees(&e, &Matrix3::zeros()).is_none());
        assert!(nees(&e, &-Matrix3::identity()).is_none());
        assert!(nees(&e, &Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)).is_none());
        assert!(nees(&e, &Matrix3::from_element(f64::NAN)).is_none());
    }

    #[test]
    fn orientation_error_is_the_body_frame_perturbation() {
        let truth = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.4);
        let d = Vector3::new(0.01, -0.02, 0.03);
        let est = truth * so3::exp(&d);
        assert!((orientation_error(&est, &truth) - d).norm() < 1e-14);
    }
}
