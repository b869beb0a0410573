//! Strapdown integration of the nominal state over one interval between two samples.
//!
//! Scheme (docs/imu.md derives and measures it), with w_i = gyro_i - b_g,
//! a_i = accel_i - b_a for the samples s0, s1 and dt = t1 - t0:
//! - orientation: R1 = R0 Exp(theta), theta = dt (w0 + w1)/2 + dt^2/12 w0 x w1:
//!   the exact SO(3) exponential of the interval's mean bias-corrected rate, plus
//!   the coning term that makes theta exact to second order for a rate varying
//!   linearly over the interval (Bortz; it cut the measured drift by a third);
//! - world acceleration at both ends, each with its own attitude:
//!   A0 = R0 a0 + g_W, A1 = R1 a1 + g_W;
//! - velocity and position exact for a world acceleration linear in time
//!   between A0 and A1: v1 = v0 + dt (A0 + A1)/2,
//!   p1 = p0 + dt v0 + dt^2 (A0/3 + A1/6).
//!
//! Biases are held constant over the interval (their random walk only enters Q).

use super::state::ImuState;
use crate::data::ImuSample;
use eskf::so3;
use nalgebra::{Matrix3, Vector3};

/// World gravity, m/s^2: z up, g_W = [0, 0, -9.81].
pub const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -GRAVITY_MAGNITUDE);
/// |g_W|, m/s^2.
pub const GRAVITY_MAGNITUDE: f64 = 9.81;

/// The quantities of one integration step that its Jacobians reuse.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Step {
    pub dt: f64,
    /// Rotation vector of the interval, body frame.
    pub theta: Vector3<f64>,
    /// gyro1 - gyro0 (bias free), for the coning term's bias Jacobian.
    pub d_gyro: Vector3<f64>,
    /// Exp(theta) as a matrix.
    pub d_r: Matrix3<f64>,
    pub r0: Matrix3<f64>,
    pub r1: Matrix3<f64>,
    /// Bias-corrected specific forces at the two ends, IMU frame.
    pub a0: Vector3<f64>,
    pub a1: Vector3<f64>,
}

/// Integrates `state` (valid at `s0.t`) to `s1.t` with the samples s0 and s1.
///
/// A zero or negative interval returns the state unchanged; the caller decides
/// whether out-of-order samples are an error.
pub fn integrate(state: &ImuState, s0: &ImuSample, s1: &ImuSample) -> ImuState {
    step(state, s0, s1).0
}

pub(crate) fn step(state: &ImuState, s0: &ImuSample, s1: &ImuSample) -> (ImuState, Step) {
    let dt = s1.t.seconds_since(s0.t).max(0.0);
    let w0 = s0.gyro - state.b_g;
    let w1 = s1.gyro - state.b_g;
    // Mean rate plus the coning term; see the module doc.
    let theta = (w0 + w1) * (0.5 * dt) + w0.cross(&w1) * (dt * dt / 12.0);
    let dq = so3::exp(&theta);
    // Renormalise: thousands of products would otherwise drift off the unit sphere.
    let q1 = nalgebra::UnitQuaternion::new_normalize(*(state.q * dq).quaternion());
    let r0 = *state.q.to_rotation_matrix().matrix();
    let r1 = *q1.to_rotation_matrix().matrix();
    let a0 = s0.accel - state.b_a;
    let a1 = s1.accel - state.b_a;
    let acc0 = r0 * a0 + GRAVITY;
    let acc1 = r1 * a1 + GRAVITY;
    let v1 = state.v + (acc0 + acc1) * (0.5 * dt);
    let p1 = state.p + state.v * dt + (acc0 / 3.0 + acc1 / 6.0) * (dt * dt);
    let next = ImuState { p: p1, q: q1, v: v1, b_a: state.b_a, b_g: state.b_g };
    let d_r = *dq.to_rotation_matrix().matrix();
    (next, Step { dt, theta, d_gyro: s1.gyro - s0.gyro, d_r, r0, r1, a0, a1 })
}
