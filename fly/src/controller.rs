//! The cascaded flight controller: position PID → desired acceleration → collective thrust
//! and attitude (Lee et al. 2010 on SO(3), tilt-limited) → body-rate command → torques.
//!
//! It sees only a [`ControlState`], which the closed loop fills from the estimator's output.

use super::error::FlyConfigError;
use super::quadrotor::{MotorCommand, QuadrotorParams};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use rio_sim::error::Section;
use sensors::imu::GRAVITY;
use serde::{Deserialize, Serialize};

/// Controller gains and limits. The defaults put the position loop near 2 rad/s, the
/// attitude loop at 8 1/s and the rate loop at 25 1/s: each about three times faster than
/// the one around it, and the rate loop well inside the motors' 33 rad/s bandwidth.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Gains {
    /// Position error to acceleration, x y z, 1/s^2.
    pub position: [f64; 3],
    /// Velocity error to acceleration, 1/s.
    pub velocity: [f64; 3],
    /// Integral of the position error to acceleration, 1/s^3 (airborne only).
    pub integral: [f64; 3],
    /// The integral's contribution is clipped to this, m/s^2.
    pub integral_limit_m_s2: f64,
    /// Only position errors smaller than this are integrated (per axis), m: a large step
    /// does not wind the integrator up.
    pub integral_zone_m: f64,
    /// Attitude error to body-rate command, 1/s (roll, pitch, yaw).
    pub attitude: [f64; 3],
    /// Body-rate error to angular acceleration, 1/s.
    pub rate: [f64; 3],
    /// Largest tilt the position loop may ask for, deg.
    pub max_tilt_deg: f64,
    /// Body-rate command limits, rad/s (roll, pitch, yaw).
    pub max_rate_rad_s: [f64; 3],
    /// Largest horizontal and vertical acceleration command, m/s^2.
    pub max_acceleration_m_s2: [f64; 2],
}

impl Default for Gains {
    fn default() -> Self {
        Gains {
            position: [4.0, 4.0, 5.0],
            velocity: [3.2, 3.2, 4.0],
            integral: [0.6, 0.6, 1.0],
            integral_limit_m_s2: 1.0,
            integral_zone_m: 0.1,
            attitude: [8.0, 8.0, 4.0],
            rate: [25.0, 25.0, 12.0],
            max_tilt_deg: 30.0,
            max_rate_rad_s: [3.0, 3.0, 1.5],
            max_acceleration_m_s2: [4.0, 4.0],
        }
    }
}

impl Gains {
    /// Checks every gain and limit; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FlyConfigError> {
        let s = Section("gains");
        let positive: [(&'static str, &[f64]); 6] = [
            ("position", &self.position),
            ("velocity", &self.velocity),
            ("attitude", &self.attitude),
            ("rate", &self.rate),
            ("max_rate_rad_s", &self.max_rate_rad_s),
            ("max_acceleration_m_s2", &self.max_acceleration_m_s2),
        ];
        for (name, values) in positive {
            for &x in values {
                s.check(x.is_finite() && x > 0.0, name, "positive", x)?;
            }
        }
        for &x in &self.integral {
            s.check(x.is_finite() && x >= 0.0, "integral", "non-negative", x)?;
        }
        s.check(self.integral_limit_m_s2 >= 0.0, "integral_limit_m_s2", "non-negative", self.integral_limit_m_s2)?;
        s.check(self.integral_zone_m >= 0.0, "integral_zone_m", "non-negative", self.integral_zone_m)?;
        let tilt = self.max_tilt_deg;
        s.check(tilt > 0.0 && tilt < 80.0, "max_tilt_deg", "in (0, 80)", tilt)?;
        Ok(())
    }
}

/// Where the vehicle should be: position, velocity, acceleration feed-forward, yaw.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setpoint {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub a: Vector3<f64>,
    pub yaw: f64,
    /// Yaw rate feed-forward, rad/s.
    pub yaw_rate: f64,
}

impl Setpoint {
    /// Hold `p` facing `yaw`.
    pub fn hold(p: Vector3<f64>, yaw: f64) -> Self {
        Setpoint { p, v: Vector3::zeros(), a: Vector3::zeros(), yaw, yaw_rate: 0.0 }
    }
}

/// What the controller knows of the vehicle (from the estimator).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlState {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    /// R_WB.
    pub q: UnitQuaternion<f64>,
    /// Body rate, rad/s.
    pub w: Vector3<f64>,
}

/// One controller step's output and intermediate commands (for the logs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    pub command: MotorCommand,
    /// Collective thrust asked for, N.
    pub thrust: f64,
    pub attitude: UnitQuaternion<f64>,
    pub rate: Vector3<f64>,
}

/// The cascaded controller with its integrator.
#[derive(Clone, Debug)]
pub struct Controller {
    pub gains: Gains,
    mass: f64,
    inertia: Vector3<f64>,
    drag: f64,
    integral: Vector3<f64>,
}

impl Controller {
    /// A controller for a vehicle of `params` (its model: mass, inertia, drag).
    pub fn new(gains: Gains, params: &QuadrotorParams) -> Result<Self, FlyConfigError> {
        gains.validate()?;
        params.validate()?;
        Ok(Controller {
            gains,
            mass: params.mass_kg,
            inertia: params.inertia(),
            drag: params.drag_n_s_m,
            integral: Vector3::zeros(),
        })
    }

    /// Clears the integrator (e.g. on the ground).
    pub fn reset(&mut self) {
        self.integral = Vector3::zeros();
    }

    /// One step of `dt` seconds towards `sp` from `x`; `integrate` enables the integrator
    /// (off on the ground, where the contact force would wind it up).
    pub fn update(&mut self, sp: &Setpoint, x: &ControlState, dt: f64, integrate: bool) -> ControlOutput {
        let g = &self.gains;
        let kp = Vector3::from(g.position);
        let kv = Vector3::from(g.velocity);
        let ki = Vector3::from(g.integral);
        let e_p = sp.p - x.p;
        let e_v = sp.v - x.v;
        if integrate && dt > 0.0 {
            // Anti-windup: integrate small errors only, and never beyond the limit.
            for k in 0..3 {
                if e_p[k].abs() < g.integral_zone_m {
                    self.integral[k] += e_p[k] * dt;
                }
                if ki[k] > 0.0 {
                    let bound = g.integral_limit_m_s2 / ki[k];
                    self.integral[k] = self.integral[k].clamp(-bound, bound);
                }
            }
        }
        let mut acc = sp.a + kp.component_mul(&e_p) + kv.component_mul(&e_v) + ki.component_mul(&self.integral);
        // Acceleration limits: horizontal norm and vertical.
        let [h_max, v_max] = g.max_acceleration_m_s2;
        let h = acc.xy().norm();
        if h > h_max {
            acc.x *= h_max / h;
            acc.y *= h_max / h;
        }
        acc.z = acc.z.clamp(-v_max.min(0.8 * GRAVITY.norm()), v_max);
        // Thrust vector: m (a - g) plus the drag the model expects at this velocity.
        let mut f = (acc - GRAVITY) * self.mass + x.v * self.drag;
        // Tilt limit: keep the vertical component, shorten the horizontal one.
        let f_h = f.xy().norm();
        let f_h_max = f.z.max(0.2 * self.mass * GRAVITY.norm()) * g.max_tilt_deg.to_radians().tan();
        f.z = f.z.max(0.2 * self.mass * GRAVITY.norm());
        if f_h > f_h_max {
            f.x *= f_h_max / f_h;
            f.y *= f_h_max / f_h;
        }
        let z_d = f.normalize();
        let (s, c) = sp.yaw.sin_cos();
        let x_c = Vector3::new(c, s, 0.0);
        let y_d = z_d.cross(&x_c).normalize();
        let x_d = y_d.cross(&z_d);
        let r_d = Matrix3::from_columns(&[x_d, y_d, z_d]);
        let attitude = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r_d));
        let r = *x.q.to_rotation_matrix().matrix();
        // Thrust along the current body z: the part of f the vehicle can produce now.
        let thrust = f.dot(&(r * Vector3::z())).max(0.0);
        // e_R = vee(R_d^T R - R^T R_d) / 2: zero at the goal, the rotation vector to first order.
        let m = r_d.transpose() * r - r.transpose() * r_d;
        let e_r = 0.5 * Vector3::new(m[(2, 1)], m[(0, 2)], m[(1, 0)]);
        // Yaw-rate feed-forward, in the body frame.
        let ff = r.transpose() * Vector3::new(0.0, 0.0, sp.yaw_rate);
        let mut rate = -Vector3::from(g.attitude).component_mul(&e_r) + ff;
        for k in 0..3 {
            rate[k] = rate[k].clamp(-g.max_rate_rad_s[k], g.max_rate_rad_s[k]);
        }
        let jw = self.inertia.component_mul(&x.w);
        let torque = self.inertia.component_mul(&Vector3::from(g.rate).component_mul(&(rate - x.w))) + x.w.cross(&jw);
        ControlOutput { command: MotorCommand::Wrench { thrust, torque }, thrust, attitude, rate }
    }
}
