//! Position accuracy metrics of matched pose pairs: path length, MAE, drift, ATE, and the
//! calibration error. All take positions already matched pair by pair.

use eskf::so3;
use nalgebra::{UnitQuaternion, Vector3};
use sensors::Extrinsics;

/// Length of the polyline through `positions`, m.
pub fn path_length(positions: &[Vector3<f64>]) -> f64 {
    positions.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// Per-axis mean absolute error (paper eq. 8): `Σ|x_i − y_i| / N` for each axis.
pub fn mae_per_axis(estimate: &[Vector3<f64>], truth: &[Vector3<f64>]) -> Vector3<f64> {
    let n = estimate.len().min(truth.len());
    if n == 0 {
        return Vector3::zeros();
    }
    let sum = estimate.iter().zip(truth).fold(Vector3::zeros(), |s, (e, g)| s + (e - g).abs());
    sum / n as f64
}

/// Root mean square of the position error norms, m.
pub fn rmse(estimate: &[Vector3<f64>], truth: &[Vector3<f64>]) -> f64 {
    let n = estimate.len().min(truth.len());
    if n == 0 {
        return 0.0;
    }
    let sq: f64 = estimate.iter().zip(truth).map(|(e, g)| (e - g).norm_squared()).sum();
    (sq / n as f64).sqrt()
}

/// RMS of the rotation angle of `R_gtᵀ R_est`, degrees.
pub fn orientation_rmse_deg(estimate: &[UnitQuaternion<f64>], truth: &[UnitQuaternion<f64>]) -> f64 {
    let n = estimate.len().min(truth.len());
    if n == 0 {
        return 0.0;
    }
    let sq: f64 = estimate.iter().zip(truth).map(|(e, g)| so3::log(&(g.inverse() * e)).norm_squared()).sum();
    (sq / n as f64).sqrt().to_degrees()
}

/// Translation (m) and rotation (deg, angle of `R_trueᵀ R_est`) error of an extrinsic
/// calibration.
pub fn calibration_error(estimate: &Extrinsics, truth: &Extrinsics) -> (f64, f64) {
    let dt = (estimate.translation - truth.translation).norm();
    let dr = so3::log(&(truth.rotation.inverse() * estimate.rotation)).norm().to_degrees();
    (dt, dr)
}

/// `Σ (Δt_i/σ_t,i)² + Σ (Δθ_i/σ_θ,i)²` from `from` to `to`, with `sigmas` the per-axis σ
/// (translation m along the IMU's axes, rotation rad about the sensor's, `Δθ = Log(R_fromᵀ
/// R_to)`, a right perturbation): the calibration's NEES (6 degrees of freedom) when `from`
/// is the truth and `sigmas` the estimate's.
pub fn extrinsics_in_sigmas(from: &Extrinsics, to: &Extrinsics, sigmas: &(Vector3<f64>, Vector3<f64>)) -> f64 {
    let dt = to.translation - from.translation;
    let dr = so3::log(&(from.rotation.inverse() * to.rotation));
    let (st, sr) = sigmas;
    (0..3).map(|i| (dt[i] / st[i]).powi(2) + (dr[i] / sr[i]).powi(2)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mae_and_rmse_on_a_hand_computed_case() {
        let truth = [Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0)];
        let est = [Vector3::new(0.1, -0.2, 0.0), Vector3::new(1.0, 0.4, 0.3), Vector3::new(1.7, 0.0, -0.3)];
        let mae = mae_per_axis(&est, &truth);
        // x: (0.1 + 0 + 0.3)/3, y: (0.2 + 0.4 + 0)/3, z: (0 + 0.3 + 0.3)/3.
        assert!((mae - Vector3::new(0.4 / 3.0, 0.2, 0.2)).norm() < 1e-15);
        // Squared norms 0.05, 0.25, 0.18.
        assert!((rmse(&est, &truth) - (0.48f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(path_length(&truth), 2.0);
    }

    #[test]
    fn calibration_error_of_a_known_offset() {
        let truth = Extrinsics::identity();
        let est = Extrinsics {
            translation: Vector3::new(0.03, 0.04, 0.0),
            rotation: UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 2f64.to_radians()),
        };
        let (dt, dr) = calibration_error(&est, &truth);
        assert!((dt - 0.05).abs() < 1e-15 && (dr - 2.0).abs() < 1e-12);
        // σ 1 cm and 1° per axis: (3² + 4²) + 2² = 29.
        let sigmas = (Vector3::repeat(0.01), Vector3::repeat(1f64.to_radians()));
        assert!((extrinsics_in_sigmas(&truth, &est, &sigmas) - 29.0).abs() < 1e-9);
    }
}
