//! A trajectory that never moves.

use super::{Kinematics, Trajectory};
use nalgebra::{UnitQuaternion, Vector3};

/// The IMU at rest at a fixed pose (possibly tilted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stationary {
    pub p: Vector3<f64>,
    /// R_WI.
    pub q: UnitQuaternion<f64>,
}

impl Stationary {
    pub fn new(p: Vector3<f64>, q: UnitQuaternion<f64>) -> Self {
        Stationary { p, q }
    }

    /// At the origin, level, facing +x.
    pub fn level() -> Self {
        Stationary { p: Vector3::zeros(), q: UnitQuaternion::identity() }
    }
}

impl Trajectory for Stationary {
    fn kinematics(&self, _t: f64) -> Kinematics {
        Kinematics {
            p: self.p,
            q: self.q,
            v: Vector3::zeros(),
            a: Vector3::zeros(),
            w: Vector3::zeros(),
            w_dot: Vector3::zeros(),
        }
    }
}
