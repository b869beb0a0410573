//! A smooth 3D trajectory: every position coordinate and every Euler angle is
//! an offset, a linear drift and a sum of sinusoids, so all derivatives are analytic.

use super::{Kinematics, Trajectory};
use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// One term `amplitude * sin(2 pi freq_hz t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sinusoid {
    pub amplitude: f64,
    pub freq_hz: f64,
    /// rad.
    pub phase: f64,
}

impl Sinusoid {
    pub fn new(amplitude: f64, freq_hz: f64, phase: f64) -> Self {
        Sinusoid { amplitude, freq_hz, phase }
    }
}

/// A scalar signal `offset + slope t + sum_k sin terms`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SinusoidChannel {
    pub offset: f64,
    pub slope: f64,
    pub terms: Vec<Sinusoid>,
}

impl SinusoidChannel {
    pub fn constant(offset: f64) -> Self {
        SinusoidChannel { offset, slope: 0.0, terms: Vec::new() }
    }

    pub fn new(offset: f64, slope: f64, terms: Vec<Sinusoid>) -> Self {
        SinusoidChannel { offset, slope, terms }
    }

    /// Value and its first and second time derivatives at `t` seconds.
    pub fn eval(&self, t: f64) -> [f64; 3] {
        let mut out = [self.offset + self.slope * t, self.slope, 0.0];
        for s in &self.terms {
            let w = TAU * s.freq_hz;
            let (sn, cs) = (w * t + s.phase).sin_cos();
            out[0] += s.amplitude * sn;
            out[1] += s.amplitude * w * cs;
            out[2] -= s.amplitude * w * w * sn;
        }
        out
    }
}

/// Position channels in the world frame and orientation as ZYX Euler angles:
/// R_WI = Rz(yaw) Ry(pitch) Rx(roll) (nalgebra's `from_euler_angles(roll, pitch, yaw)`).
///
/// Body rate from the Euler rates (roll phi, pitch th, yaw psi):
/// w = [phi' - psi' sin th, th' cos phi + psi' cos th sin phi, -th' sin phi + psi' cos th cos phi],
/// and w_dot its exact time derivative. Pitch near +-90 deg is allowed: the map
/// from Euler rates to body rate is smooth everywhere (only its inverse is singular).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SinusoidTrajectory {
    pub x: SinusoidChannel,
    pub y: SinusoidChannel,
    pub z: SinusoidChannel,
    pub roll: SinusoidChannel,
    pub pitch: SinusoidChannel,
    pub yaw: SinusoidChannel,
}

impl SinusoidTrajectory {
    /// A gentle UAV-like flight in a 6 m x 4 m x 1.5 m volume: a wandering loop at
    /// up to about 1.2 m/s, roll and pitch up to about 15 deg, yaw sweeping while
    /// slowly turning. Body rates stay below about 0.6 rad/s.
    pub fn flight() -> Self {
        let s = Sinusoid::new;
        SinusoidTrajectory {
            x: SinusoidChannel::new(0.0, 0.0, vec![s(2.5, 0.07, 0.0), s(0.4, 0.31, 1.0)]),
            y: SinusoidChannel::new(0.0, 0.0, vec![s(1.8, 0.09, 0.5), s(0.3, 0.37, 2.0)]),
            z: SinusoidChannel::new(1.2, 0.0, vec![s(0.5, 0.13, 0.0), s(0.1, 0.53, 0.3)]),
            roll: SinusoidChannel::new(0.0, 0.0, vec![s(0.2, 0.23, 0.2), s(0.05, 0.41, 0.0)]),
            pitch: SinusoidChannel::new(0.05, 0.0, vec![s(0.15, 0.19, 1.7), s(0.04, 0.37, 0.4)]),
            yaw: SinusoidChannel::new(0.3, 0.05, vec![s(0.75, 0.06, 0.0), s(0.1, 0.29, 1.0)]),
        }
    }

    /// An agile flight: [`Self::flight`]'s path with roll and pitch up to about
    /// 20 deg and content up to 1.1 Hz, rates up to about 1.5 rad/s and angular
    /// accelerations of several rad/s^2. A stress case for integration schemes.
    pub fn agile() -> Self {
        let s = Sinusoid::new;
        SinusoidTrajectory {
            roll: SinusoidChannel::new(0.0, 0.0, vec![s(0.25, 0.41, 0.2), s(0.08, 1.1, 0.0)]),
            pitch: SinusoidChannel::new(0.05, 0.0, vec![s(0.2, 0.43, 1.7), s(0.06, 0.9, 0.4)]),
            yaw: SinusoidChannel::new(0.3, 0.05, vec![s(0.75, 0.06, 0.0), s(0.15, 0.7, 1.0)]),
            ..Self::flight()
        }
    }
}

impl Trajectory for SinusoidTrajectory {
    fn kinematics(&self, t: f64) -> Kinematics {
        let [x, vx, ax] = self.x.eval(t);
        let [y, vy, ay] = self.y.eval(t);
        let [z, vz, az] = self.z.eval(t);
        let [phi, dphi, ddphi] = self.roll.eval(t);
        let [th, dth, ddth] = self.pitch.eval(t);
        let [psi, dpsi, ddpsi] = self.yaw.eval(t);
        let (sf, cf) = phi.sin_cos();
        let (st, ct) = th.sin_cos();
        let w = Vector3::new(dphi - dpsi * st, dth * cf + dpsi * ct * sf, -dth * sf + dpsi * ct * cf);
        // d/dt of each component of w above, term by term.
        let w_dot = Vector3::new(
            ddphi - ddpsi * st - dpsi * dth * ct,
            ddth * cf - dth * dphi * sf + ddpsi * ct * sf - dpsi * dth * st * sf + dpsi * dphi * ct * cf,
            -ddth * sf - dth * dphi * cf + ddpsi * ct * cf - dpsi * dth * st * cf - dpsi * dphi * ct * sf,
        );
        Kinematics {
            p: Vector3::new(x, y, z),
            q: UnitQuaternion::from_euler_angles(phi, th, psi),
            v: Vector3::new(vx, vy, vz),
            a: Vector3::new(ax, ay, az),
            w,
            w_dot,
        }
    }
}
