//! Our frames to MAVLink's, stated once (docs/flight-stack.md has the same formulas).
//!
//! - World: ours (W) is z up with an arbitrary heading. It is taken as ENU (x East, y North,
//!   z Up), as MAVROS does, and sent in NED axes: `p_N = R_NE p_W` with
//!   `R_NE = [[0,1,0],[1,0,0],[0,0,-1]]` (north = y_W, east = x_W, down = -z_W).
//! - Body: our IMU frame I is FLU (x forward, y left, z up); MAVLink's body is FRD:
//!   `R_IF = diag(1,-1,-1)` maps FRD coordinates to FLU (it is its own inverse).
//! - Orientation: `R_NF = R_NE · R_WI · R_IF`, i.e. `q_NED_FRD = q_NED_ENU ⊗ q_WI ⊗ q_FLU_FRD`
//!   with `q_NED_ENU = (w 0, x 1/√2, y 1/√2, z 0)` and `q_FLU_FRD = (0, 1, 0, 0)`.
//!   Level and facing +x_W (east) is yaw +90° in NED.
//! - Velocity: ODOMETRY's vx, vy, vz are in `child_frame_id`, here MAV_FRAME_BODY_FRD:
//!   `v_F = R_IF (R_WIᵀ v_W)`.
//! - Angular rates: body FRD, `ω_F = R_IF (ω̃ − b_g)` from the gyro sample at the estimate's
//!   time and the estimated gyro bias.
//! - Covariances: the estimate carries the diagonal of the error-state covariance (position
//!   in W, orientation δθ in the body, right perturbation; velocity in W). Position:
//!   `diag(σ²_y, σ²_x, σ²_z)` in NED (a permutation, so exact for the diagonal).
//!   Orientation: the body δθ variances are sent as roll, pitch, yaw variances (FRD flips only
//!   signs, so the variances are unchanged; body-axis angle errors stand in for Euler-angle
//!   errors, exact at small tilt, as autopilots read them). Velocity (body FRD, full 3×3):
//!   `Σ_vF = R_IF (R_WIᵀ Σ_vW R_WI + [v_I]× Σ_θ [v_I]×ᵀ) R_IF` with `v_I = R_WIᵀ v_W`, the
//!   orientation term from `R_WI Exp(δθ)`. Position–orientation cross terms are 0 (the
//!   estimate keeps only the diagonal); the angular-rate rows, which the filter does not
//!   estimate, are NaN ("unknown" in MAVLink).

use super::messages::{Odometry, MAV_ESTIMATOR_TYPE_VIO, MAV_FRAME_BODY_FRD, MAV_FRAME_LOCAL_FRD, MAV_FRAME_LOCAL_NED};
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion, Vector3};
use rio::Estimate;

/// Which local frame the pose is declared in. The numbers are the same (NED axes built from
/// our ENU-like world); only `frame_id` differs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MavFrameChoice {
    /// MAV_FRAME_LOCAL_FRD: z down with an arbitrary heading. Our world's heading is not
    /// tied to north, and ArduPilot accepts ODOMETRY only in this frame; PX4 accepts it too.
    #[default]
    LocalFrd,
    /// MAV_FRAME_LOCAL_NED: only if the world's y axis really points north (PX4).
    LocalNed,
}

impl MavFrameChoice {
    pub fn frame_id(self) -> u8 {
        match self {
            MavFrameChoice::LocalFrd => MAV_FRAME_LOCAL_FRD,
            MavFrameChoice::LocalNed => MAV_FRAME_LOCAL_NED,
        }
    }
}

/// `R_NE`: ENU (our world) coordinates to NED.
pub fn r_ned_enu() -> Matrix3<f64> {
    Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, -1.0)
}

/// `R_IF`: FRD body coordinates to FLU (our IMU frame); its own inverse.
pub fn r_flu_frd() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
}

/// `q_NED_ENU`: 180° about (x + y)/√2.
pub fn q_ned_enu() -> UnitQuaternion<f64> {
    let h = std::f64::consts::FRAC_1_SQRT_2;
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, h, h, 0.0))
}

/// `q_FLU_FRD`: 180° about x.
pub fn q_flu_frd() -> UnitQuaternion<f64> {
    UnitQuaternion::new_unchecked(Quaternion::new(0.0, 1.0, 0.0, 0.0))
}

/// World (ENU) position to NED.
pub fn position_ned(p_w: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(p_w.y, p_w.x, -p_w.z)
}

/// NED position back to our world.
pub fn position_world(p_n: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(p_n.y, p_n.x, -p_n.z)
}

/// `q_NED_FRD = q_NED_ENU ⊗ q_WI ⊗ q_FLU_FRD`.
pub fn orientation_ned_frd(q_wi: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    q_ned_enu() * q_wi * q_flu_frd()
}

/// `q_WI = q_NED_ENU⁻¹ ⊗ q_NED_FRD ⊗ q_FLU_FRD⁻¹`.
pub fn orientation_world(q_nf: &UnitQuaternion<f64>) -> UnitQuaternion<f64> {
    q_ned_enu().inverse() * q_nf * q_flu_frd().inverse()
}

/// World velocity to body FRD.
pub fn velocity_body_frd(q_wi: &UnitQuaternion<f64>, v_w: &Vector3<f64>) -> Vector3<f64> {
    r_flu_frd() * q_wi.inverse_transform_vector(v_w)
}

/// Body FLU vector (e.g. an angular rate) to FRD.
pub fn flu_to_frd(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.x, -v.y, -v.z)
}

/// Index of entry (i, j), i ≤ j, in MAVLink's row-major upper triangle of a 6×6 matrix.
pub fn upper_index(i: usize, j: usize) -> usize {
    debug_assert!(i <= j && j < 6);
    // Rows before i hold 6, 5, .., 6 - i + 1 entries.
    6 * i - i * i.saturating_sub(1) / 2 + (j - i)
}

/// The pose covariance (x y z roll pitch yaw, NED / FRD) from the world position and body
/// orientation variances.
pub fn pose_covariance(position_var_w: &[f64; 3], theta_var: &[f64; 3]) -> [f32; 21] {
    let mut c = [0.0f32; 21];
    let p_ned = [position_var_w[1], position_var_w[0], position_var_w[2]];
    for k in 0..3 {
        c[upper_index(k, k)] = p_ned[k] as f32;
        c[upper_index(k + 3, k + 3)] = theta_var[k] as f32;
    }
    c
}

fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The body-FRD velocity covariance (3×3) from the world velocity and body orientation
/// variances: `R_IF (R_WIᵀ Σ_vW R_WI + [v_I]× Σ_θ [v_I]×ᵀ) R_IF`.
pub fn velocity_covariance_frd(
    q_wi: &UnitQuaternion<f64>,
    v_w: &Vector3<f64>,
    velocity_var_w: &[f64; 3],
    theta_var: &[f64; 3],
) -> Matrix3<f64> {
    let r: Rotation3<f64> = q_wi.to_rotation_matrix();
    let r = r.matrix();
    let v_i = r.transpose() * v_w;
    let s = skew(&v_i);
    let sigma_v = Matrix3::from_diagonal(&Vector3::from(*velocity_var_w));
    let sigma_t = Matrix3::from_diagonal(&Vector3::from(*theta_var));
    let c_i = r.transpose() * sigma_v * r + s * sigma_t * s.transpose();
    r_flu_frd() * c_i * r_flu_frd()
}

/// ODOMETRY's velocity covariance: the 3×3 velocity block, NaN for the angular-rate rows.
pub fn velocity_covariance(block: &Matrix3<f64>) -> [f32; 21] {
    let mut c = [f32::NAN; 21];
    for i in 0..3 {
        for j in i..3 {
            c[upper_index(i, j)] = block[(i, j)] as f32;
        }
    }
    c
}

/// Standard deviation of the position at which [`quality`] is 50 %.
pub const QUALITY_HALF_SIGMA_M: f64 = 0.1;

/// A quality percentage from the position uncertainty: `100 / (1 + σ/0.1 m)` with σ the norm
/// of the position standard deviations, 1..=100; -1 if the estimate is not finite. A
/// heuristic (MAVLink leaves the scale to the sender); autopilots can gate on it
/// (ArduPilot's VISO_QUAL_MIN).
pub fn quality(position_var_w: &[f64; 3], finite: bool) -> i8 {
    let s = position_var_w.iter().map(|v| v.max(0.0)).sum::<f64>().sqrt();
    if !finite || !s.is_finite() {
        return -1;
    }
    (100.0 / (1.0 + s / QUALITY_HALF_SIGMA_M)).round().clamp(1.0, 100.0) as i8
}

/// Microseconds of `t` for `time_usec` (times before zero are sent as 0).
pub fn time_usec(t: eskf::Time) -> u64 {
    u64::try_from(t.0.max(0) / 1000).unwrap_or(0)
}

/// The ODOMETRY of one estimate. `gyro` is the gyroscope sample (FLU, rad/s) at the
/// estimate's time; without it the angular rates are NaN (unknown).
pub fn to_odometry(e: &Estimate, gyro: Option<Vector3<f64>>, frame: MavFrameChoice) -> Odometry {
    let s = &e.state;
    let var = &e.imu_variance;
    let p_var = [var[0], var[1], var[2]];
    let t_var = [var[3], var[4], var[5]];
    let v_var = [var[6], var[7], var[8]];
    let p = position_ned(&s.p);
    let mut q = orientation_ned_frd(&s.q).into_inner();
    if q.w < 0.0 {
        q = -q;
    }
    let v = velocity_body_frd(&s.q, &s.v);
    let rate = gyro.map_or(Vector3::repeat(f64::NAN), |w| flu_to_frd(&(w - s.b_g)));
    let finite = p.iter().chain(q.coords.iter()).chain(v.iter()).all(|x| x.is_finite());
    let f3 = |v: Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
    Odometry {
        time_usec: time_usec(e.t),
        frame_id: frame.frame_id(),
        child_frame_id: MAV_FRAME_BODY_FRD,
        position: f3(p),
        q: [q.w as f32, q.i as f32, q.j as f32, q.k as f32],
        velocity: f3(v),
        angular_rate: f3(rate),
        pose_covariance: pose_covariance(&p_var, &t_var),
        velocity_covariance: velocity_covariance(&velocity_covariance_frd(&s.q, &s.v, &v_var, &t_var)),
        reset_counter: 0,
        estimator_type: MAV_ESTIMATOR_TYPE_VIO,
        quality: quality(&p_var, finite),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;
    use sensors::PoseCovariance;
    use std::f64::consts::{FRAC_PI_2, PI};

    /// Yaw, pitch, roll (ZYX Euler angles, as autopilots report them) of `q`.
    fn ypr(q: &UnitQuaternion<f64>) -> (f64, f64, f64) {
        let (roll, pitch, yaw) = q.euler_angles();
        (yaw, pitch, roll)
    }

    #[test]
    fn fixed_rotations_match_their_matrices() {
        assert_relative_eq!(q_ned_enu().to_rotation_matrix().matrix(), &r_ned_enu(), epsilon = 1e-15);
        assert_relative_eq!(q_flu_frd().to_rotation_matrix().matrix(), &r_flu_frd(), epsilon = 1e-15);
        assert_relative_eq!(r_ned_enu().determinant(), 1.0);
    }

    #[test]
    fn level_facing_east_is_yaw_90_in_ned() {
        let q = orientation_ned_frd(&UnitQuaternion::identity());
        let (yaw, pitch, roll) = ypr(&q);
        assert_relative_eq!(yaw, FRAC_PI_2, epsilon = 1e-12);
        assert_relative_eq!(pitch, 0.0, epsilon = 1e-12);
        assert_relative_eq!(roll, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn level_facing_north_is_yaw_0() {
        // Facing +y_W (north): our yaw +90° about z up.
        let q = orientation_ned_frd(&UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2));
        let (yaw, pitch, roll) = ypr(&q);
        assert_relative_eq!(yaw, 0.0, epsilon = 1e-12);
        assert_relative_eq!(pitch, 0.0, epsilon = 1e-12);
        assert_relative_eq!(roll, 0.0, epsilon = 1e-12);
        // Facing west (yaw 180° in W) is yaw -90° in NED.
        let (yaw, _, _) = ypr(&orientation_ned_frd(&UnitQuaternion::from_euler_angles(0.0, 0.0, PI)));
        assert_relative_eq!(yaw, -FRAC_PI_2, epsilon = 1e-12);
    }

    #[test]
    fn nose_up_is_positive_pitch_and_right_wing_down_positive_roll() {
        // Facing north, nose up by 0.3 rad: in FLU that is a negative rotation about y (left).
        let q_wi =
            UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2) * UnitQuaternion::from_euler_angles(0.0, -0.3, 0.0);
        let (yaw, pitch, roll) = ypr(&orientation_ned_frd(&q_wi));
        assert_relative_eq!(yaw, 0.0, epsilon = 1e-12);
        assert_relative_eq!(pitch, 0.3, epsilon = 1e-12);
        assert_relative_eq!(roll, 0.0, epsilon = 1e-12);
        // Right side down: rotation about forward x; in FLU the left wing rises = +x rotation.
        let q_wi =
            UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2) * UnitQuaternion::from_euler_angles(0.2, 0.0, 0.0);
        let (_, _, roll) = ypr(&orientation_ned_frd(&q_wi));
        assert_relative_eq!(roll, 0.2, epsilon = 1e-12);
    }

    #[test]
    fn positions_and_velocities() {
        assert_eq!(position_ned(&Vector3::new(1.0, 2.0, 3.0)), Vector3::new(2.0, 1.0, -3.0));
        // Flying east while facing east: forward in FRD. Climbing: negative z (down) in FRD.
        let v = velocity_body_frd(&UnitQuaternion::identity(), &Vector3::new(2.0, 0.0, 1.0));
        assert_relative_eq!(v, Vector3::new(2.0, 0.0, -1.0), epsilon = 1e-15);
        // Facing north and moving east: to the right, +y in FRD.
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2);
        assert_relative_eq!(
            velocity_body_frd(&q, &Vector3::new(1.0, 0.0, 0.0)),
            Vector3::new(0.0, 1.0, 0.0),
            epsilon = 1e-15
        );
        // Turning left (yaw up about z in FLU) is a negative yaw rate in FRD.
        assert_eq!(flu_to_frd(&Vector3::new(0.1, 0.2, 0.3)), Vector3::new(0.1, -0.2, -0.3));
    }

    #[test]
    fn upper_triangle_indices() {
        let diag: Vec<usize> = (0..6).map(|k| upper_index(k, k)).collect();
        assert_eq!(diag, vec![0, 6, 11, 15, 18, 20]);
        assert_eq!(upper_index(0, 5), 5);
        assert_eq!(upper_index(1, 2), 7);
        assert_eq!(upper_index(4, 5), 19);
    }

    #[test]
    fn pose_covariance_swaps_x_and_y() {
        let c = pose_covariance(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]);
        assert_eq!([c[0], c[6], c[11], c[15], c[18], c[20]], [2.0, 1.0, 3.0, 4.0, 5.0, 6.0]);
        assert_eq!(c[1], 0.0);
    }

    #[test]
    fn velocity_covariance_rotates_with_the_body() {
        // Facing north, world x (east) variance becomes body y (right) variance; at rest the
        // orientation adds nothing.
        let q = UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2);
        let c = velocity_covariance_frd(&q, &Vector3::zeros(), &[4.0, 1.0, 9.0], &[0.5, 0.5, 0.5]);
        assert_relative_eq!(c, Matrix3::from_diagonal(&Vector3::new(1.0, 4.0, 9.0)), epsilon = 1e-12);
        // Moving forward at 10 m/s with yaw variance 0.01: sideways variance 10² · 0.01 = 1.
        let c = velocity_covariance_frd(
            &UnitQuaternion::identity(),
            &Vector3::new(10.0, 0.0, 0.0),
            &[0.0; 3],
            &[0.0, 0.0, 0.01],
        );
        assert_relative_eq!(c[(1, 1)], 1.0, epsilon = 1e-12);
        assert_relative_eq!(c[(0, 0)], 0.0, epsilon = 1e-12);
        let m = velocity_covariance(&c);
        assert!(m[15].is_nan() && m[3].is_nan(), "angular-rate entries are unknown");
        assert_eq!(m[6], 1.0);
    }

    #[test]
    fn quality_falls_with_sigma() {
        assert_eq!(quality(&[0.0; 3], true), 100);
        assert_eq!(quality(&[0.01, 0.0, 0.0], true), 50);
        assert_eq!(quality(&[1e6; 3], true), 1);
        assert_eq!(quality(&[0.01; 3], false), -1);
    }

    #[test]
    fn an_estimate_becomes_an_odometry() {
        use sensors::imu::ImuState;
        // Facing north (yaw +90° about z up), 2 m up, flying north at 1 m/s, turning left.
        let e = Estimate {
            t: eskf::Time(1_500_000_000),
            state: ImuState {
                p: Vector3::new(1.0, 2.0, 3.0),
                q: UnitQuaternion::from_euler_angles(0.0, 0.0, FRAC_PI_2),
                v: Vector3::new(0.0, 1.0, 0.0),
                b_a: Vector3::zeros(),
                b_g: Vector3::new(0.0, 0.0, 0.05),
            },
            covariance: PoseCovariance::from_sigmas([0.1; 3], [0.01; 3]),
            imu_variance: [0.01, 0.04, 0.09, 1e-4, 2e-4, 3e-4, 0.25, 0.5, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            extrinsics: sensors::Extrinsics::default(),
        };
        let o = to_odometry(&e, Some(Vector3::new(0.0, 0.0, 0.25)), MavFrameChoice::LocalFrd);
        assert_eq!(o.time_usec, 1_500_000);
        assert_eq!((o.frame_id, o.child_frame_id, o.estimator_type), (20, 12, 3));
        assert_eq!(o.position, [2.0, 1.0, -3.0]);
        // Facing north in NED: the identity.
        assert!((o.q[0] - 1.0).abs() < 1e-7 && o.q[1..].iter().all(|c| c.abs() < 1e-7), "{:?}", o.q);
        assert!((o.velocity[0] - 1.0).abs() < 1e-7 && o.velocity[1].abs() < 1e-7 && o.velocity[2].abs() < 1e-7);
        // 0.25 rad/s measured, 0.05 of it bias, left turn: yawspeed -0.2 in FRD.
        assert!((o.angular_rate[2] + 0.2).abs() < 1e-7 && o.angular_rate[0] == 0.0);
        assert_eq!(
            [o.pose_covariance[0], o.pose_covariance[6], o.pose_covariance[11], o.pose_covariance[20]],
            [0.04, 0.01, 0.09, 3e-4]
        );
        // σ = √0.14 = 0.374 m: 100 / (1 + 3.74) = 21 %.
        assert_eq!(o.quality, 21);
        assert_eq!(o.reset_counter, 0);
        let o = to_odometry(&e, None, MavFrameChoice::LocalNed);
        assert_eq!(o.frame_id, 1);
        assert!(o.angular_rate.iter().all(|w| w.is_nan()), "no gyro sample: rates unknown");
    }

    proptest! {
        #[test]
        fn round_trips(
            x in -100.0..100.0f64, y in -100.0..100.0f64, z in -100.0..100.0f64,
            roll in -3.0..3.0f64, pitch in -1.5..1.5f64, yaw in -3.1..3.1f64,
            vx in -20.0..20.0f64, vy in -20.0..20.0f64, vz in -20.0..20.0f64,
        ) {
            let p = Vector3::new(x, y, z);
            prop_assert!((position_world(&position_ned(&p)) - p).norm() < 1e-12);
            let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
            prop_assert!(orientation_world(&orientation_ned_frd(&q)).angle_to(&q) < 1e-9);
            // The body velocity in FRD, rotated by q_NED_FRD, is the world velocity in NED.
            let v = Vector3::new(vx, vy, vz);
            let v_f = velocity_body_frd(&q, &v);
            let v_n = orientation_ned_frd(&q) * v_f;
            prop_assert!((position_world(&v_n) - v).norm() < 1e-9);
        }
    }
}
