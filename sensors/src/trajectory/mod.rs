//! Closed-form trajectories of the IMU frame and ideal or noisy IMU streams from them.
//!
//! A [`Trajectory`] reports, at any time, the pose, velocity, acceleration,
//! angular rate and angular acceleration of the IMU frame, all analytic and
//! mutually consistent, so that synthetic IMU data integrates back exactly
//! (up to the integration scheme's own error). The simulator reuses them.

mod rng;
mod sinusoid;
mod stationary;
mod synth;

pub use rng::GaussianRng;
pub use sinusoid::{Sinusoid, SinusoidChannel, SinusoidTrajectory};
pub use stationary::Stationary;
pub use synth::{ideal_imu_samples, sample_times, NoisyImu};

use crate::data::{ImuSample, StampedPose};
use crate::imu::GRAVITY;
use eskf::Time;
use nalgebra::{UnitQuaternion, Vector3};

/// The full kinematic state of the IMU frame at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kinematics {
    /// World-frame position of the IMU origin, m.
    pub p: Vector3<f64>,
    /// R_WI: rotates IMU-frame vectors into the world.
    pub q: UnitQuaternion<f64>,
    /// World-frame velocity, m/s.
    pub v: Vector3<f64>,
    /// World-frame acceleration (not specific force), m/s^2.
    pub a: Vector3<f64>,
    /// Angular rate of the IMU frame relative to the world, IMU frame: vee(R^T dR/dt), rad/s.
    pub w: Vector3<f64>,
    /// Time derivative of `w` (IMU-frame components), rad/s^2.
    pub w_dot: Vector3<f64>,
}

impl Kinematics {
    /// What an ideal accelerometer reads: f = R_WI^T (a_W - g_W).
    pub fn specific_force(&self) -> Vector3<f64> {
        self.q.inverse_transform_vector(&(self.a - GRAVITY))
    }

    /// The noise-free, bias-free IMU sample at time `t`.
    pub fn ideal_sample(&self, t: Time) -> ImuSample {
        ImuSample { t, accel: self.specific_force(), gyro: self.w }
    }

    /// The pose as ground truth at time `t`.
    pub fn pose(&self, t: Time) -> StampedPose {
        StampedPose { t, position: self.p, orientation: self.q }
    }
}

/// A trajectory of the IMU frame, in closed form.
///
/// `t` is seconds since the trajectory's own origin (any real value, negative
/// included); the synthesisers map recording times onto it.
pub trait Trajectory {
    fn kinematics(&self, t: f64) -> Kinematics;
}

impl<T: Trajectory + ?Sized> Trajectory for &T {
    fn kinematics(&self, t: f64) -> Kinematics {
        (**self).kinematics(t)
    }
}

impl<T: Trajectory + ?Sized> Trajectory for Box<T> {
    fn kinematics(&self, t: f64) -> Kinematics {
        (**self).kinematics(t)
    }
}
