//! Aligning an estimated trajectory to the ground truth before computing ATE.
//!
//! Both methods find the rigid transform `T` minimising `Σ |T·p_est,i − p_gt,i|²` over the
//! matched positions (orientations do not enter, as in evo's `-a`):
//! - SE(3): Umeyama (1991) without scale: 6 DoF.
//! - 4-DoF: translation and a rotation about world z only. Roll and pitch are observable with
//!   an IMU (gravity), so only yaw and position are gauge freedoms of VIO/RIO; aligning them
//!   alone does not hide tilt errors.

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// The transform that maps estimate-world coordinates into the truth world.
pub type Alignment = Isometry3<f64>;

fn centroid(points: &[Vector3<f64>]) -> Vector3<f64> {
    points.iter().fold(Vector3::zeros(), |a, p| a + p) / points.len().max(1) as f64
}

/// Umeyama's closed form without scale. `None` for empty or mismatched input, or if the
/// SVD does not converge (it only fails on non-finite data, which the caller rejects).
pub fn umeyama_se3(estimate: &[Vector3<f64>], truth: &[Vector3<f64>]) -> Option<Alignment> {
    if estimate.is_empty() || estimate.len() != truth.len() {
        return None;
    }
    let (mu_e, mu_g) = (centroid(estimate), centroid(truth));
    let sigma = estimate.iter().zip(truth).fold(Matrix3::zeros(), |s, (e, g)| s + (g - mu_g) * (e - mu_e).transpose())
        / estimate.len() as f64;
    let svd = sigma.try_svd(true, true, 1e-15, 1000)?;
    let (u, v_t) = (svd.u?, svd.v_t?);
    // A reflection is not a rotation: flip the weakest axis when det(U Vᵀ) < 0.
    let mut s = Matrix3::identity();
    if (u * v_t).determinant() < 0.0 {
        s[(2, 2)] = -1.0;
    }
    let r = u * s * v_t;
    let rotation = UnitQuaternion::from_matrix(&r);
    let t = mu_g - rotation * mu_e;
    Some(Isometry3::from_parts(Translation3::from(t), rotation))
}

/// Position and yaw (rotation about world z) alignment, closed form: after centring, the
/// best yaw is `atan2(Σ e×g · z, Σ e_xy·g_xy)`; the height offset is the mean difference.
pub fn align_4dof(estimate: &[Vector3<f64>], truth: &[Vector3<f64>]) -> Option<Alignment> {
    if estimate.is_empty() || estimate.len() != truth.len() {
        return None;
    }
    let (mu_e, mu_g) = (centroid(estimate), centroid(truth));
    let (mut sin_sum, mut cos_sum) = (0.0, 0.0);
    for (e, g) in estimate.iter().zip(truth) {
        let (e, g) = (e - mu_e, g - mu_g);
        sin_sum += e.x * g.y - e.y * g.x;
        cos_sum += e.x * g.x + e.y * g.y;
    }
    // Both sums are zero when the xy track is a point: yaw is then unobservable; keep 0.
    let yaw = sin_sum.atan2(cos_sum);
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw);
    let t = mu_g - rotation * mu_e;
    Some(Isometry3::from_parts(Translation3::from(t), rotation))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track() -> Vec<Vector3<f64>> {
        (0..50)
            .map(|i| {
                let s = i as f64 * 0.2;
                Vector3::new(3.0 * s.sin(), 2.0 * (2.0 * s).sin(), 1.0 + 0.3 * s.cos())
            })
            .collect()
    }

    fn apply(t: &Alignment, p: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        p.iter().map(|x| t.transform_point(&(*x).into()).coords).collect()
    }

    #[test]
    fn se3_recovers_a_known_offset_exactly() {
        let truth = track();
        let offset = Isometry3::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, -0.2, 2.5));
        let estimate = apply(&offset.inverse(), &truth);
        let found = umeyama_se3(&estimate, &truth).unwrap();
        assert!((found.to_homogeneous() - offset.to_homogeneous()).abs().max() < 1e-12);
    }

    #[test]
    fn four_dof_recovers_a_known_yaw_and_translation_exactly() {
        let truth = track();
        let offset = Isometry3::new(Vector3::new(-0.7, 4.0, 0.2), Vector3::new(0.0, 0.0, -2.9));
        let estimate = apply(&offset.inverse(), &truth);
        let found = align_4dof(&estimate, &truth).unwrap();
        assert!((found.to_homogeneous() - offset.to_homogeneous()).abs().max() < 1e-12);
    }

    #[test]
    fn four_dof_leaves_tilt_unaligned() {
        let truth = track();
        let tilt = Isometry3::new(Vector3::zeros(), Vector3::new(0.05, 0.0, 0.0));
        let estimate = apply(&tilt, &truth);
        let found = align_4dof(&estimate, &truth).unwrap();
        let (roll, pitch, _) = found.rotation.euler_angles();
        assert!(roll.abs() < 1e-12 && pitch.abs() < 1e-12);
    }

    #[test]
    fn mismatched_or_empty_input_is_none() {
        assert!(umeyama_se3(&[], &[]).is_none());
        assert!(align_4dof(&track(), &track()[1..]).is_none());
    }
}
