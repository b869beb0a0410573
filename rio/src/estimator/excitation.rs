//! Which axes of the extrinsic rotation a scan can inform (docs/rio-models.md,
//! "Calibration axes the motion does not excite").
//!
//! The radar's measurements see the extrinsic rotation through the motion: the Doppler
//! update's sensitivity to it, `∂v_R/∂δθ = [v̂_R]×`, is built from the predicted velocity,
//! and about an axis `e` it is the velocity's part perpendicular to `e`; the distance
//! updates see it through the displacement between scans. At rest that part is the
//! velocity estimate's own error, whatever the axis; in a vertical climb or descent, about
//! the vertical, it is the error of the horizontal velocity. The EKF takes it as
//! information all the same, scan after scan, and that error, correlated over those scans,
//! turns the calibration: on the simulated mission started 20° off, seed 2, a 4 s take-off
//! turned it by 30° about the vertical, and the flight after it did not undo the turn. So
//! where the world-frame velocity is not significantly non-zero (its χ²(3) below the 99 %
//! quantile) no axis is informed, and where its horizontal part is not (χ²(2)), the
//! rotation about the vertical is not: for every radar update of the scan those axes are
//! held (eskf::Filter::hold_directions), so that the updates neither move nor learn them.

use eskf::chi2;
use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector2, Vector3};

/// Probability of the significance tests of the velocity.
pub const SIGNIFICANCE: f64 = 0.99;

/// The axes (radar frame, as the columns of a 3 × k matrix) of the extrinsic rotation that
/// the body's motion does not excite: all three when the world-frame `velocity` is not
/// significant under its `covariance`, the world vertical when its horizontal part is not,
/// none otherwise. `r_wi` is the IMU's orientation and `r_ir` the extrinsic rotation.
pub fn unexcited_rotation_axes(
    velocity: &Vector3<f64>,
    covariance: &Matrix3<f64>,
    r_wi: &UnitQuaternion<f64>,
    r_ir: &UnitQuaternion<f64>,
) -> Option<DMatrix<f64>> {
    let significant =
        |statistic: Option<f64>, dof: usize| statistic.is_none_or(|s| s >= chi2::quantile_cached(SIGNIFICANCE, dof));
    let full = covariance.try_inverse().map(|inverse| (velocity.transpose() * inverse * velocity)[(0, 0)]);
    if !significant(full, 3) {
        return Some(DMatrix::identity(3, 3));
    }
    let horizontal = Vector2::new(velocity.x, velocity.y);
    let block = covariance.fixed_view::<2, 2>(0, 0).into_owned();
    let statistic = block.try_inverse().map(|inverse| (horizontal.transpose() * inverse * horizontal)[(0, 0)]);
    if significant(statistic, 2) {
        return None;
    }
    let vertical = (r_wi * r_ir).inverse_transform_vector(&Vector3::z());
    Some(DMatrix::from_column_slice(3, 1, vertical.as_slice()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The radar pitched 45° down about the IMU's y axis, the IMU level.
    fn rotations() -> (UnitQuaternion<f64>, UnitQuaternion<f64>) {
        (UnitQuaternion::identity(), UnitQuaternion::from_euler_angles(0.0, 45f64.to_radians(), 0.0))
    }

    #[test]
    fn at_rest_every_axis_and_in_a_climb_the_vertical_is_held() {
        let (r_wi, r_ir) = rotations();
        let covariance = Matrix3::identity() * 0.01f64.powi(2);
        let rest = unexcited_rotation_axes(&Vector3::new(0.01, -0.01, 0.005), &covariance, &r_wi, &r_ir);
        assert_eq!(rest, Some(DMatrix::identity(3, 3)));
        let climb = unexcited_rotation_axes(&Vector3::new(0.01, -0.01, 0.3), &covariance, &r_wi, &r_ir).unwrap();
        // The world vertical in the radar frame: R_IRᵀ e_z.
        let vertical = r_ir.inverse_transform_vector(&Vector3::z());
        assert_eq!(climb.ncols(), 1);
        assert!((climb.column(0) - vertical).norm() < 1e-12, "{climb}");
        assert!(unexcited_rotation_axes(&Vector3::new(0.3, 0.0, 0.0), &covariance, &r_wi, &r_ir).is_none());
        // The same slow horizontal velocity is significant when it is well known.
        let slow = Vector3::new(0.01, -0.01, 0.3);
        assert!(unexcited_rotation_axes(&slow, &(Matrix3::identity() * 1e-6), &r_wi, &r_ir).is_none());
    }

    #[test]
    fn an_exact_velocity_excites_every_axis() {
        let (r_wi, r_ir) = rotations();
        assert!(unexcited_rotation_axes(&Vector3::new(0.0, 0.0, 0.3), &Matrix3::zeros(), &r_wi, &r_ir).is_none());
    }
}
