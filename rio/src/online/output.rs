//! What the online estimator publishes at IMU rate.

use eskf::Time;
use nalgebra::{UnitQuaternion, Vector3};
use sensors::imu::ImuState;
use sensors::ImuSample;

/// The estimate at one instant, with what a controller needs beside the state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Output {
    pub t: Time,
    /// Position, orientation R_WI, velocity and biases.
    pub state: ImuState,
    /// Body rate, IMU frame, gyro bias removed, rad/s.
    pub angular_velocity: Vector3<f64>,
    /// World-frame acceleration (specific force with bias removed, rotated, plus gravity), m/s².
    pub acceleration: Vector3<f64>,
}

impl Output {
    /// The output at `t` with the rates of the IMU reading `imu`.
    pub fn new(t: Time, state: ImuState, imu: &ImuSample) -> Self {
        let acceleration = state.q * (imu.accel - state.b_a) + sensors::imu::GRAVITY;
        Output { t, state, angular_velocity: imu.gyro - state.b_g, acceleration }
    }

    pub fn position(&self) -> Vector3<f64> {
        self.state.p
    }

    pub fn orientation(&self) -> UnitQuaternion<f64> {
        self.state.q
    }

    pub fn velocity(&self) -> Vector3<f64> {
        self.state.v
    }
}
