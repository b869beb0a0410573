//! The simulated vehicle: a rigid-body quadrotor in X configuration with four rotors
//! (first-order motor lag, thrust limits), linear drag and a flat ground it rests on.
//!
//! The body frame is the IMU frame (x forward, y left, z up; docs/conventions.md) and the
//! centre of mass is at the IMU origin, so the simulated IMU reads the body's own motion.

use super::error::FlyConfigError;
use nalgebra::{Matrix4, UnitQuaternion, Vector3, Vector4};
use rio_sim::error::Section;
use sensors::imu::GRAVITY;
use sensors::trajectory::Kinematics;
use serde::{Deserialize, Serialize};

/// Physical parameters (a 0.9 kg indoor quadrotor with 5-inch propellers by default).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct QuadrotorParams {
    /// kg.
    pub mass_kg: f64,
    /// Principal moments of inertia about body x, y, z, kg m^2.
    pub inertia_kg_m2: [f64; 3],
    /// Distance from the centre to each rotor, m (rotors on the diagonals).
    pub arm_m: f64,
    /// Largest thrust of one rotor, N.
    pub rotor_thrust_max_n: f64,
    /// Idle thrust of one rotor while armed, N.
    pub rotor_thrust_min_n: f64,
    /// Rotor speed-up/slow-down time constant, s.
    pub motor_time_constant_s: f64,
    /// Reaction torque about body z per newton of rotor thrust, m.
    pub yaw_moment_m: f64,
    /// Linear aerodynamic drag, world frame, N per m/s.
    pub drag_n_s_m: f64,
    /// Rotational damping, N m per rad/s.
    pub angular_drag_nm_s: f64,
    /// Height of the ground (take-off pad) in the world, m.
    pub ground_z_m: f64,
}

impl Default for QuadrotorParams {
    fn default() -> Self {
        QuadrotorParams {
            mass_kg: 0.9,
            inertia_kg_m2: [5.0e-3, 5.0e-3, 9.0e-3],
            arm_m: 0.16,
            rotor_thrust_max_n: 5.5,
            rotor_thrust_min_n: 0.1,
            motor_time_constant_s: 0.03,
            yaw_moment_m: 0.016,
            drag_n_s_m: 0.25,
            angular_drag_nm_s: 2.0e-3,
            ground_z_m: 0.0,
        }
    }
}

impl QuadrotorParams {
    /// Checks every parameter; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FlyConfigError> {
        let s = Section("quadrotor");
        let [ix, iy, iz] = self.inertia_kg_m2;
        for (name, x) in [
            ("mass_kg", self.mass_kg),
            ("inertia_kg_m2", ix),
            ("inertia_kg_m2", iy),
            ("inertia_kg_m2", iz),
            ("arm_m", self.arm_m),
            ("rotor_thrust_max_n", self.rotor_thrust_max_n),
            ("motor_time_constant_s", self.motor_time_constant_s),
            ("yaw_moment_m", self.yaw_moment_m),
        ] {
            s.check(x.is_finite() && x > 0.0, name, "positive", x)?;
        }
        let (min, max) = (self.rotor_thrust_min_n, self.rotor_thrust_max_n);
        s.check(
            min >= 0.0 && min < max,
            "rotor_thrust_min_n",
            format!("in [0, {max}) (below rotor_thrust_max_n)"),
            min,
        )?;
        s.check(self.drag_n_s_m >= 0.0, "drag_n_s_m", "non-negative", self.drag_n_s_m)?;
        s.check(self.angular_drag_nm_s >= 0.0, "angular_drag_nm_s", "non-negative", self.angular_drag_nm_s)?;
        s.check(self.ground_z_m.is_finite(), "ground_z_m", "finite", self.ground_z_m)?;
        s.check_rule(
            4.0 * self.rotor_thrust_max_n >= 1.5 * self.mass_kg * 9.81,
            "thrust-to-weight below 1.5 cannot fly the mission (4 rotor_thrust_max_n against mass_kg)",
        )?;
        Ok(())
    }

    pub fn inertia(&self) -> Vector3<f64> {
        Vector3::from(self.inertia_kg_m2)
    }

    /// Hover thrust of the whole vehicle, N.
    pub fn weight(&self) -> f64 {
        self.mass_kg * GRAVITY.norm()
    }

    /// The mixer: rotor thrusts to [collective thrust, torque x, y, z]. Rotors 0..4 at
    /// (+x,+y), (-x,-y) spinning one way and (+x,-y), (-x,+y) the other.
    fn mixer(&self) -> Matrix4<f64> {
        let d = self.arm_m / std::f64::consts::SQRT_2;
        let k = self.yaw_moment_m;
        // Columns: rotors; rows: F, tau_x = sum y_i T_i, tau_y = -sum x_i T_i, tau_z = k s_i T_i.
        Matrix4::new(1.0, 1.0, 1.0, 1.0, d, -d, -d, d, -d, d, -d, d, k, k, -k, -k)
    }
}

/// What the flight controller asks of the motors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MotorCommand {
    /// Rotors stopped.
    Disarmed,
    /// Rotors at idle thrust.
    Idle,
    /// Collective thrust (N, along body z) and body torques (N m); the mixer allocates and
    /// clips them to the rotor limits.
    Wrench { thrust: f64, torque: Vector3<f64> },
}

/// The vehicle's true state and its motors.
#[derive(Clone, Debug)]
pub struct Quadrotor {
    pub params: QuadrotorParams,
    /// World-frame position, m.
    pub p: Vector3<f64>,
    /// World-frame velocity, m/s.
    pub v: Vector3<f64>,
    /// R_WB.
    pub q: UnitQuaternion<f64>,
    /// Body rate, body frame, rad/s.
    pub w: Vector3<f64>,
    /// Actual rotor thrusts, N.
    pub rotors: Vector4<f64>,
    /// Commanded rotor thrusts, N (what the motors converge to).
    pub rotor_commands: Vector4<f64>,
    /// Resting on the ground (contact force holds it).
    pub on_ground: bool,
    /// Vertical speed at the last touch-down, m/s (negative: downwards).
    pub last_touchdown_speed: Option<f64>,
    mixer: Matrix4<f64>,
    mixer_inv: Matrix4<f64>,
}

impl Quadrotor {
    /// At rest on the ground at `p` (its z is put on the ground), level with heading `yaw`.
    pub fn on_ground(params: QuadrotorParams, p: Vector3<f64>, yaw: f64) -> Result<Self, FlyConfigError> {
        params.validate()?;
        let mixer = params.mixer();
        let mixer_inv = mixer.try_inverse().ok_or(FlyConfigError::SingularMixer)?;
        let p = Vector3::new(p.x, p.y, params.ground_z_m);
        Ok(Quadrotor {
            params,
            p,
            v: Vector3::zeros(),
            q: UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
            w: Vector3::zeros(),
            rotors: Vector4::zeros(),
            rotor_commands: Vector4::zeros(),
            on_ground: true,
            last_touchdown_speed: None,
            mixer,
            mixer_inv,
        })
    }

    /// In the air at `p`, level with heading `yaw`, the rotors at hover thrust.
    pub fn hovering(params: QuadrotorParams, p: Vector3<f64>, yaw: f64) -> Result<Self, FlyConfigError> {
        let mut quad = Quadrotor::on_ground(params, p, yaw)?;
        quad.p = p;
        quad.on_ground = p.z <= quad.params.ground_z_m;
        quad.rotors = Vector4::repeat(quad.params.weight() / 4.0);
        quad.rotor_commands = quad.rotors;
        Ok(quad)
    }

    /// Sets the rotor thrust commands from `cmd` (held until the next call).
    pub fn command(&mut self, cmd: MotorCommand) {
        let (lo, hi) = (self.params.rotor_thrust_min_n, self.params.rotor_thrust_max_n);
        self.rotor_commands = match cmd {
            MotorCommand::Disarmed => Vector4::zeros(),
            MotorCommand::Idle => Vector4::repeat(lo),
            MotorCommand::Wrench { thrust, torque } => {
                let base = self.mixer_inv * Vector4::new(thrust, torque.x, torque.y, 0.0);
                let yaw = self.mixer_inv * Vector4::new(0.0, 0.0, 0.0, torque.z);
                // Saturated: keep thrust and tilt (they keep the vehicle in the air) and
                // scale the yaw torque down until every rotor fits; then clip.
                let mut share: f64 = 1.0;
                for i in 0..4 {
                    let (b, y) = (base[i].clamp(lo, hi), yaw[i]);
                    if b + y > hi {
                        share = share.min((hi - b) / y);
                    } else if b + y < lo {
                        share = share.min((lo - b) / y);
                    }
                }
                (base + yaw * share.max(0.0)).map(|x| x.clamp(lo, hi))
            }
        };
    }

    /// Collective thrust (N) and body torque (N m) of the actual rotor thrusts.
    pub fn wrench(&self) -> (f64, Vector3<f64>) {
        let u = self.mixer * self.rotors;
        (u[0], Vector3::new(u[1], u[2], u[3]))
    }

    /// World acceleration and body angular acceleration in free flight.
    fn free_derivatives(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (thrust, torque) = self.wrench();
        let par = &self.params;
        let force = self.q * Vector3::new(0.0, 0.0, thrust) - self.v * par.drag_n_s_m;
        let a = force / par.mass_kg + GRAVITY;
        let j = par.inertia();
        let jw = j.component_mul(&self.w);
        let w_dot = (torque - self.w.cross(&jw) - self.w * par.angular_drag_nm_s).component_div(&j);
        (a, w_dot)
    }

    /// Whether the ground holds the vehicle: on it and the thrust does not lift it.
    fn held_by_ground(&self, a: &Vector3<f64>) -> bool {
        self.on_ground && a.z <= 0.0
    }

    /// The full kinematics now (what an ideal IMU at the centre of mass measures).
    pub fn kinematics(&self) -> Kinematics {
        let (a, w_dot) = self.free_derivatives();
        if self.held_by_ground(&a) {
            return Kinematics {
                p: self.p,
                q: self.q,
                v: Vector3::zeros(),
                a: Vector3::zeros(),
                w: self.w,
                w_dot: Vector3::zeros(),
            };
        }
        Kinematics { p: self.p, q: self.q, v: self.v, a, w: self.w, w_dot }
    }

    /// Advances by `dt` seconds (semi-implicit Euler; call with dt of 1 ms or less).
    pub fn step(&mut self, dt: f64) {
        if dt <= 0.0 {
            return;
        }
        // Motor lag, exact for a constant command over the step.
        let blend = 1.0 - (-dt / self.params.motor_time_constant_s).exp();
        self.rotors += (self.rotor_commands - self.rotors) * blend;
        let (a, w_dot) = self.free_derivatives();
        if self.held_by_ground(&a) {
            self.v = Vector3::zeros();
            self.w = Vector3::zeros();
            return;
        }
        self.on_ground = false;
        self.v += a * dt;
        self.p += self.v * dt;
        self.w += w_dot * dt;
        self.q = UnitQuaternion::new_normalize(*(self.q * UnitQuaternion::from_scaled_axis(self.w * dt)).quaternion());
        if self.p.z <= self.params.ground_z_m {
            // Touch-down: the landing gear stops the vehicle and levels it (yaw kept).
            self.last_touchdown_speed = Some(self.v.z);
            self.p.z = self.params.ground_z_m;
            self.v = Vector3::zeros();
            self.w = Vector3::zeros();
            let (_, _, yaw) = self.q.euler_angles();
            self.q = UnitQuaternion::from_euler_angles(0.0, 0.0, yaw);
            self.on_ground = true;
        }
    }

    /// Angle between body z and world z, rad.
    pub fn tilt(&self) -> f64 {
        (self.q * Vector3::z()).z.clamp(-1.0, 1.0).acos()
    }
}
