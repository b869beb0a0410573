//! The world frame of inertial odometry, defined by the start.
//!
//! Gravity fixes roll and pitch, but nothing an IMU (or a radar looking at an unknown
//! world) measures fixes the world's origin or its heading: position and yaw are a gauge,
//! chosen, not estimated. So the start pose *defines* the world frame and carries no
//! uncertainty: a yaw or position variance at the start is information the updates could
//! spend, and an EKF linearised at changing estimates spends it (the yaw jumps while the
//! vehicle rests). After [`define_world_frame`] the yaw and position variances grow only
//! with the IMU's noise.

use super::initialization::ImuInit;
use super::state::{IDX_P, IDX_THETA};
use super::transition::ImuMatrix;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// Places `init` at `position` with heading `yaw` (rad, about world z), keeping its roll
/// and pitch, and removes the gauge from its covariance: the position error is zero, and
/// the orientation error has no component about world z (the body-frame direction
/// `n = R_WIᵀ e_z`, docs/conventions.md). Every cross term goes with them, so the
/// covariance stays symmetric and positive semi-definite (`P ← M P Mᵀ`).
pub fn define_world_frame(init: &mut ImuInit, position: Vector3<f64>, yaw: f64) {
    let (roll, pitch, _) = init.state.q.euler_angles();
    init.state.q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
    init.state.p = position;
    let n = init.state.q.inverse_transform_vector(&Vector3::z());
    let mut m = ImuMatrix::identity();
    m.fixed_view_mut::<3, 3>(IDX_P, IDX_P).fill(0.0);
    m.fixed_view_mut::<3, 3>(IDX_THETA, IDX_THETA).copy_from(&(Matrix3::identity() - n * n.transpose()));
    let p = m * init.covariance * m.transpose();
    init.covariance = 0.5 * (p + p.transpose());
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imu::{ImuState, IDX_BA};
    use eskf::Time;

    fn tilted_init() -> ImuInit {
        // A random SPD covariance with cross terms everywhere.
        let a = ImuMatrix::from_fn(|i, j| ((i * 7 + j * 3) % 11) as f64 * 0.01 + if i == j { 0.1 } else { 0.0 });
        let state = ImuState { q: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.7), ..ImuState::default() };
        ImuInit { t: Time::ZERO, state, covariance: a * a.transpose() }
    }

    #[test]
    fn the_start_pose_carries_no_yaw_or_position_uncertainty() {
        let mut init = tilted_init();
        let before = init.covariance;
        define_world_frame(&mut init, Vector3::new(1.0, 2.0, 3.0), -0.4);
        let (roll, pitch, yaw) = init.state.q.euler_angles();
        assert!((roll - 0.1).abs() < 1e-12 && (pitch + 0.2).abs() < 1e-12 && (yaw + 0.4).abs() < 1e-12);
        assert_eq!(init.state.p, Vector3::new(1.0, 2.0, 3.0));
        let p = init.covariance;
        // Position rows are zero; the orientation error has no variance about world z.
        assert!(p.fixed_view::<3, 15>(IDX_P, 0).iter().all(|v| *v == 0.0));
        let n = init.state.q.inverse_transform_vector(&Vector3::z());
        let theta = p.fixed_view::<3, 3>(IDX_THETA, IDX_THETA);
        assert!((n.transpose() * theta * n)[(0, 0)].abs() < 1e-15);
        // What does not depend on the gauge is untouched.
        assert_eq!(p.fixed_view::<6, 6>(IDX_BA, IDX_BA), before.fixed_view::<6, 6>(IDX_BA, IDX_BA));
        assert!(p.symmetric_eigenvalues().min() > -1e-12);
        assert_eq!(p, p.transpose());
    }
}
