//! Error-state transition Phi and discrete process noise Q of one strapdown step.
//!
//! Both are the exact linearisation of [`super::strapdown::integrate`] (right
//! perturbation R = R_hat Exp(dtheta), error order [dp, dtheta, dv, db_a, db_g]);
//! docs/imu.md derives them. With theta = dt (w0 + w1)/2 + dt^2/12 w0 x w1,
//! dR = Exp(theta), Jr = Jr(theta), the bias Jacobian of theta
//! B = -dt I + dt^2/12 [w1 - w0]x, and M0 = -R0 [a0]x, M1 = -R1 [a1]x dR^T,
//! Nb = -R1 [a1]x Jr B:
//!
//! ```text
//! dtheta1 = dR^T dtheta0 + Jr B db_g
//! dv1     = dv0 + dt/2 (M0 + M1) dtheta0 - dt/2 (R0 + R1) db_a + dt/2 Nb db_g
//! dp1     = dp0 + dt dv0 + dt^2 (M0/3 + M1/6) dtheta0 - dt^2 (R0/3 + R1/6) db_a + dt^2/6 Nb db_g
//! ```
//!
//! The white noises enter exactly as the bias errors do (an interval-averaged
//! white noise of variance density^2 / dt); the bias random walks add
//! walk^2 * dt to the bias blocks.

use super::noise::ImuNoise;
use super::state::{ImuState, IDX_BA, IDX_BG, IDX_P, IDX_THETA, IDX_V, IMU_DOF};
use super::strapdown;
use crate::data::ImuSample;
use eskf::so3;
use nalgebra::{Matrix3, SMatrix};

/// A 15x15 matrix over the IMU error state.
pub type ImuMatrix = SMatrix<f64, IMU_DOF, IMU_DOF>;

/// The result of one propagation step.
#[derive(Clone, Copy, Debug)]
pub struct ImuPropagation {
    /// The nominal state at `s1.t`.
    pub state: ImuState,
    /// Error-state transition: e1 = Phi e0 + noise.
    pub phi: ImuMatrix,
    /// Covariance of the noise added over the step.
    pub q: ImuMatrix,
}

/// Integrates the nominal state from `s0.t` to `s1.t` and returns it with the
/// step's error-state transition Phi and process noise Q. Pure and allocation free.
pub fn propagate(state: &ImuState, s0: &ImuSample, s1: &ImuSample, noise: &ImuNoise) -> ImuPropagation {
    let (next, st) = strapdown::step(state, s0, s1);
    let dt = st.dt;
    let i3 = Matrix3::identity();
    let dr_t = st.d_r.transpose();
    // d theta / d b_g of theta = dt (w0 + w1)/2 + dt^2/12 w0 x w1, w_i = gyro_i - b_g.
    let b = so3::hat(&st.d_gyro) * (dt * dt / 12.0) - i3 * dt;
    let j_theta_bg = so3::right_jacobian(&st.theta) * b;
    let m0 = -st.r0 * so3::hat(&st.a0);
    let r1_a1x = st.r1 * so3::hat(&st.a1);
    let m1 = -r1_a1x * dr_t;
    let nb = -r1_a1x * j_theta_bg;
    let half = 0.5 * dt;
    let dt2 = dt * dt;

    // Columns of Phi for db_a and db_g without their bias-diagonal identity are also
    // the noise input matrices of n_a and n_g.
    let v_ba = -(st.r0 + st.r1) * half;
    let p_ba = -(st.r0 / 3.0 + st.r1 / 6.0) * dt2;
    let v_bg = nb * half;
    let p_bg = nb * (dt2 / 6.0);

    let mut phi = ImuMatrix::identity();
    let set = |m: &mut ImuMatrix, r: usize, c: usize, b: &Matrix3<f64>| {
        m.fixed_view_mut::<3, 3>(r, c).copy_from(b);
    };
    set(&mut phi, IDX_P, IDX_V, &(i3 * dt));
    set(&mut phi, IDX_P, IDX_THETA, &((m0 / 3.0 + m1 / 6.0) * dt2));
    set(&mut phi, IDX_P, IDX_BA, &p_ba);
    set(&mut phi, IDX_P, IDX_BG, &p_bg);
    set(&mut phi, IDX_THETA, IDX_THETA, &dr_t);
    set(&mut phi, IDX_THETA, IDX_BG, &j_theta_bg);
    set(&mut phi, IDX_V, IDX_THETA, &((m0 + m1) * half));
    set(&mut phi, IDX_V, IDX_BA, &v_ba);
    set(&mut phi, IDX_V, IDX_BG, &v_bg);

    let mut q = ImuMatrix::zeros();
    if dt > 0.0 {
        let mut g_a = SMatrix::<f64, IMU_DOF, 3>::zeros();
        g_a.fixed_view_mut::<3, 3>(IDX_P, 0).copy_from(&p_ba);
        g_a.fixed_view_mut::<3, 3>(IDX_V, 0).copy_from(&v_ba);
        let mut g_g = SMatrix::<f64, IMU_DOF, 3>::zeros();
        g_g.fixed_view_mut::<3, 3>(IDX_P, 0).copy_from(&p_bg);
        g_g.fixed_view_mut::<3, 3>(IDX_THETA, 0).copy_from(&j_theta_bg);
        g_g.fixed_view_mut::<3, 3>(IDX_V, 0).copy_from(&v_bg);
        let var_a = noise.accel_noise_density.powi(2) / dt;
        let var_g = noise.gyro_noise_density.powi(2) / dt;
        q = g_a * g_a.transpose() * var_a + g_g * g_g.transpose() * var_g;
        let var_ba = noise.accel_bias_random_walk.powi(2) * dt;
        let var_bg = noise.gyro_bias_random_walk.powi(2) * dt;
        for k in 0..3 {
            q[(IDX_BA + k, IDX_BA + k)] += var_ba;
            q[(IDX_BG + k, IDX_BG + k)] += var_bg;
        }
        // Exact symmetry: the products above are symmetric only to rounding.
        q = (q + q.transpose()) * 0.5;
    }
    ImuPropagation { state: next, phi, q }
}
