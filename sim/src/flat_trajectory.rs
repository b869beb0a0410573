//! A drone-like trajectory through position and yaw waypoints.
//!
//! Position and yaw are chains of septic segments, continuous up to jerk. The
//! attitude follows from differential flatness, as a multirotor flies: the body z
//! axis is along the thrust direction a - g, and the body x axis is the yaw
//! heading projected into the plane normal to it. Body rate and angular
//! acceleration come from the analytic derivatives of that construction (see
//! the `jet` module), so the IMU stream is exact for the pose stream.

use super::error::TrajectoryError;
use super::jet::Jet3;
use super::polynomial::{KnotState, SepticSegment};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use sensors::imu::GRAVITY;
use sensors::trajectory::{Kinematics, Trajectory};
use serde::{Deserialize, Serialize};

/// A setpoint of the flight: where to pass and which way to face.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Waypoint {
    /// World-frame position of the IMU, m.
    pub position: Vector3<f64>,
    /// Heading about world z, rad; unwrapped (a full turn is 2 pi, not 0).
    pub yaw: f64,
}

impl Waypoint {
    pub fn new(x: f64, y: f64, z: f64, yaw: f64) -> Self {
        Waypoint { position: Vector3::new(x, y, z), yaw }
    }
}

/// How long each segment takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentTiming {
    /// Speed between waypoints, m/s.
    pub cruise_speed: f64,
    /// Yaw rate for yaw-dominated segments, rad/s.
    pub yaw_rate: f64,
    /// Shortest segment, s.
    pub min_segment: f64,
    /// Mean acceleration of the speed ramps from and to a stop, m/s^2: near a stop a
    /// segment is flown at most at sqrt(2 a d), d the path length to the stop. The
    /// polynomial segments peak at about twice this.
    pub ramp_acceleration: f64,
    /// The flight stops at a waypoint where its path turns by more than this, rad
    /// (as a waypoint follower slows for a sharp corner, e.g. after a vertical take-off).
    pub stop_turn: f64,
}

/// The flight: at rest at the first waypoint until `rest` s, then through every
/// waypoint, then hovering at the last one forever.
#[derive(Clone, Debug)]
pub struct FlatTrajectory {
    waypoints: Vec<Waypoint>,
    /// Time of each waypoint, s (the first is the rest duration).
    knot_times: Vec<f64>,
    /// x, y, z and yaw of each segment.
    segments: Vec<[SepticSegment; 4]>,
}

/// The largest world acceleration the flatness map is used for, m/s^2:
/// far beyond an indoor flight, and well short of a 90 deg tilt or free fall.
const MAX_ACCELERATION: f64 = 5.0;

impl FlatTrajectory {
    /// Fits the segments. Waypoint velocities and accelerations are the divided
    /// differences of their neighbours (the parabola through three waypoints), jerk is zero at each
    /// waypoint, and the flight is at rest at the first and last waypoints and at sharp turns.
    pub fn through(waypoints: &[Waypoint], rest: f64, timing: &SegmentTiming) -> Result<Self, TrajectoryError> {
        if waypoints.len() < 2 {
            return Err(TrajectoryError::TooFewWaypoints { count: waypoints.len() });
        }
        let finite = |w: &Waypoint| w.position.iter().all(|x| x.is_finite()) && w.yaw.is_finite();
        if let Some(index) = waypoints.iter().position(|w| !finite(w)) {
            return Err(TrajectoryError::NonFiniteWaypoint { index });
        }
        let positive = [
            ("cruise_speed", timing.cruise_speed),
            ("yaw_rate", timing.yaw_rate),
            ("min_segment", timing.min_segment),
            ("ramp_acceleration", timing.ramp_acceleration),
            ("stop_turn", timing.stop_turn),
        ];
        if let Some(&(setting, value)) = positive.iter().find(|(_, x)| !(x.is_finite() && *x > 0.0)) {
            return Err(TrajectoryError::BadTiming { setting, value });
        }
        if !(rest.is_finite() && rest >= 0.0) {
            return Err(TrajectoryError::BadTiming { setting: "rest", value: rest });
        }
        let n = waypoints.len();
        let stops: Vec<bool> = (0..n)
            .map(|i| {
                if i == 0 || i == n - 1 {
                    return true;
                }
                let (d0, d1) = (
                    waypoints[i].position - waypoints[i - 1].position,
                    waypoints[i + 1].position - waypoints[i].position,
                );
                let cos_turn = d0.dot(&d1) / (d0.norm() * d1.norm());
                // Zero-length steps (yaw only) have no direction: stop there too.
                cos_turn.is_nan() || cos_turn < timing.stop_turn.cos()
            })
            .collect();
        // Path length at each waypoint, and from each segment's middle to the nearest stop.
        let mut along = vec![0.0];
        for w in waypoints.windows(2) {
            along.push(along[along.len() - 1] + (w[1].position - w[0].position).norm());
        }
        let stop_at: Vec<f64> = (0..n).filter(|&i| stops[i]).map(|i| along[i]).collect();
        let mut knot_times = vec![rest];
        for i in 0..n - 1 {
            let (a, b) = (&waypoints[i], &waypoints[i + 1]);
            let length = (b.position - a.position).norm();
            let middle = (along[i] + along[i + 1]) / 2.0;
            let to_stop = stop_at.iter().map(|s| (s - middle).abs()).fold(f64::INFINITY, f64::min);
            let speed = timing.cruise_speed.min((2.0 * timing.ramp_acceleration * to_stop).sqrt());
            let mut dt = length / speed;
            match (stops[i], stops[i + 1]) {
                // Rest to rest: a septic's peak acceleration is about 7.5 length / dt^2.
                (true, true) => dt = (7.5 * length / (2.0 * timing.ramp_acceleration)).sqrt(),
                // From or to rest the mean speed is about half the moving end's.
                (true, false) | (false, true) => dt *= 2.0,
                (false, false) => {}
            }
            dt = dt.max((b.yaw - a.yaw).abs() / timing.yaw_rate).max(timing.min_segment);
            knot_times.push(knot_times[i] + dt);
        }
        let channel = |w: &Waypoint, c: usize| if c < 3 { w.position[c] } else { w.yaw };
        let knot_state = |i: usize, c: usize| -> KnotState {
            if stops[i] {
                return [channel(&waypoints[i], c), 0.0, 0.0, 0.0];
            }
            let (t0, t1, t2) = (knot_times[i - 1], knot_times[i], knot_times[i + 1]);
            let (x0, x1, x2) =
                (channel(&waypoints[i - 1], c), channel(&waypoints[i], c), channel(&waypoints[i + 1], c));
            let (s0, s1) = ((x1 - x0) / (t1 - t0), (x2 - x1) / (t2 - t1));
            // Slope and curvature of the parabola through the three waypoints: unlike a
            // Catmull-Rom chord, exact for unevenly timed neighbours.
            let (d0, d1) = (t1 - t0, t2 - t1);
            [x1, (d1 * s0 + d0 * s1) / (d0 + d1), 2.0 * (s1 - s0) / (d0 + d1), 0.0]
        };
        let segments = (0..n - 1)
            .map(|i| {
                let dt = knot_times[i + 1] - knot_times[i];
                [0, 1, 2, 3].map(|c| SepticSegment::new(knot_state(i, c), knot_state(i + 1, c), dt))
            })
            .collect();
        let traj = FlatTrajectory { waypoints: waypoints.to_vec(), knot_times, segments };
        let a_max = traj.max_acceleration();
        if a_max > MAX_ACCELERATION {
            return Err(TrajectoryError::TooMuchAcceleration { acceleration: a_max, limit: MAX_ACCELERATION });
        }
        Ok(traj)
    }

    pub fn waypoints(&self) -> &[Waypoint] {
        &self.waypoints
    }

    /// When the flight reaches its last waypoint (rest included), s.
    pub fn arrival_time(&self) -> f64 {
        *self.knot_times.last().unwrap_or(&0.0)
    }

    /// When it leaves the first waypoint, s.
    pub fn departure_time(&self) -> f64 {
        self.knot_times[0]
    }

    /// Length of the flown path, m, integrating the speed at 1 kHz.
    pub fn path_length(&self) -> f64 {
        let (t0, t1) = (self.departure_time(), self.arrival_time());
        let n = ((t1 - t0) * 1000.0).ceil().max(1.0) as usize;
        let h = (t1 - t0) / n as f64;
        // Midpoint rule on |v|.
        (0..n).map(|k| self.kinematics(t0 + (k as f64 + 0.5) * h).v.norm() * h).sum()
    }

    /// Largest world acceleration over the flight (sampled at 100 Hz), m/s^2.
    pub fn max_acceleration(&self) -> f64 {
        let (t0, t1) = (self.departure_time(), self.arrival_time());
        let n = ((t1 - t0) * 100.0).ceil() as usize;
        (0..=n).map(|k| self.flat_outputs(t0 + (t1 - t0) * k as f64 / n.max(1) as f64).0[2].norm()).fold(0.0, f64::max)
    }

    /// Position derivatives 0..=4 (world) and yaw derivatives 0..=2 at `t`.
    fn flat_outputs(&self, t: f64) -> ([Vector3<f64>; 5], [f64; 3]) {
        let i = self.knot_times.partition_point(|&k| k <= t);
        let (seg, s) = match i {
            0 => (&self.segments[0], 0.0),
            i if i >= self.knot_times.len() => {
                let last = self.segments.len() - 1;
                (&self.segments[last], self.segments[last][0].duration())
            }
            i => (&self.segments[i - 1], t - self.knot_times[i - 1]),
        };
        let [x, y, z, yaw] = [0, 1, 2, 3].map(|c| seg[c].eval(s));
        let mut p = [Vector3::zeros(); 5];
        for (m, pm) in p.iter_mut().enumerate() {
            *pm = Vector3::new(x[m], y[m], z[m]);
        }
        if i == 0 || i >= self.knot_times.len() {
            // Outside the flight: at rest (eval already returns the end values).
            for pm in p.iter_mut().skip(1) {
                *pm = Vector3::zeros();
            }
            return (p, [yaw[0], 0.0, 0.0]);
        }
        (p, [yaw[0], yaw[1], yaw[2]])
    }
}

impl Trajectory for FlatTrajectory {
    fn kinematics(&self, t: f64) -> Kinematics {
        let ([p, v, a, jerk, snap], [psi, dpsi, ddpsi]) = self.flat_outputs(t);
        // Thrust direction a - g_W and the heading vector, with their derivatives.
        let thrust = Jet3::new(a - GRAVITY, jerk, snap);
        let (s, c) = psi.sin_cos();
        let heading = Jet3::new(
            Vector3::new(c, s, 0.0),
            Vector3::new(-s * dpsi, c * dpsi, 0.0),
            Vector3::new(-c * dpsi * dpsi - s * ddpsi, -s * dpsi * dpsi + c * ddpsi, 0.0),
        );
        // `through` bounds the acceleration, so neither normalisation can fail.
        let level = Jet3::new(Vector3::z(), Vector3::zeros(), Vector3::zeros());
        let zb = thrust.normalize().unwrap_or(level);
        let yb = zb.cross(&heading).normalize().unwrap_or(Jet3::new(Vector3::y(), Vector3::zeros(), Vector3::zeros()));
        let xb = yb.cross(&zb);
        let r = Matrix3::from_columns(&[xb.v, yb.v, zb.v]);
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
        // w = vee(R^T dR/dt); w_dot = vee(dR^T dR + R^T ddR), whose symmetric part vanishes.
        let w = Vector3::new(zb.v.dot(&yb.d), xb.v.dot(&zb.d), yb.v.dot(&xb.d));
        let w_dot = Vector3::new(
            zb.d.dot(&yb.d) + zb.v.dot(&yb.dd),
            xb.d.dot(&zb.d) + xb.v.dot(&zb.dd),
            yb.d.dot(&xb.d) + yb.v.dot(&xb.dd),
        );
        Kinematics { p, q, v, a, w, w_dot }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zigzag() -> FlatTrajectory {
        let wps = [
            Waypoint::new(0.0, 0.0, 0.0, 0.0),
            Waypoint::new(0.0, 0.0, 0.8, 0.0),
            Waypoint::new(0.4, 0.1, 0.9, 0.2),
            Waypoint::new(0.8, -0.1, 1.0, 0.6),
            Waypoint::new(1.1, 0.2, 0.9, 1.2),
            Waypoint::new(1.2, 0.6, 0.8, 1.0),
        ];
        let timing = SegmentTiming {
            cruise_speed: 0.5,
            yaw_rate: 0.5,
            min_segment: 0.5,
            ramp_acceleration: 0.3,
            stop_turn: 1.0,
        };
        FlatTrajectory::through(&wps, 3.0, &timing).unwrap()
    }

    #[test]
    fn starts_at_rest_level_and_passes_the_waypoints() {
        let traj = zigzag();
        for &t in &[-1.0, 0.0, 2.9, 3.0] {
            let k = traj.kinematics(t);
            assert!(k.p.norm() < 1e-12 && k.v.norm() < 1e-12 && k.w.norm() < 1e-12, "at rest at {t}");
            assert!(k.q.angle() < 1e-12);
        }
        for (w, &t) in traj.waypoints.iter().zip(&traj.knot_times) {
            assert!((traj.kinematics(t).p - w.position).norm() < 1e-9);
        }
        let end = traj.kinematics(traj.arrival_time() + 5.0);
        assert!(end.v.norm() < 1e-12 && end.w.norm() < 1e-12);
    }

    #[test]
    fn derivatives_are_consistent_with_the_pose() {
        let traj = zigzag();
        let h = 1e-5;
        let mut t = 3.01;
        while t < traj.arrival_time() {
            let (a, k, b) = (traj.kinematics(t - h), traj.kinematics(t), traj.kinematics(t + h));
            assert!(((b.p - a.p) / (2.0 * h) - k.v).norm() < 1e-7, "velocity at {t}");
            assert!(((b.v - a.v) / (2.0 * h) - k.a).norm() < 1e-7, "acceleration at {t}");
            // Body rate from the rotation's derivative: Log(R(t-h)^T R(t+h)) / 2h.
            let w_num = (a.q.inverse() * b.q).scaled_axis() / (2.0 * h);
            assert!((w_num - k.w).norm() < 1e-7, "rate at {t}: {w_num} vs {}", k.w);
            assert!(((b.w - a.w) / (2.0 * h) - k.w_dot).norm() < 1e-6, "angular acceleration at {t}");
            // The thrust is along body z: no sideways specific force.
            let f = k.specific_force();
            assert!(f.x.abs() < 1e-9 && f.y.abs() < 1e-9 && f.z > 9.0);
            t += 0.173;
        }
    }

    #[test]
    fn rejects_bad_input() {
        let timing = SegmentTiming {
            cruise_speed: 0.5,
            yaw_rate: 0.5,
            min_segment: 0.5,
            ramp_acceleration: 0.3,
            stop_turn: 1.0,
        };
        let one = [Waypoint::new(0.0, 0.0, 0.0, 0.0)];
        assert_eq!(
            FlatTrajectory::through(&one, 3.0, &timing).err(),
            Some(TrajectoryError::TooFewWaypoints { count: 1 })
        );
        let wps = [Waypoint::new(0.0, 0.0, 0.0, 0.0), Waypoint::new(f64::NAN, 0.0, 0.0, 0.0)];
        assert_eq!(
            FlatTrajectory::through(&wps, 3.0, &timing).err(),
            Some(TrajectoryError::NonFiniteWaypoint { index: 1 })
        );
        let slow = SegmentTiming { yaw_rate: 0.0, ..timing };
        let e = FlatTrajectory::through(&wps[..1].repeat(2), 3.0, &slow).err();
        assert_eq!(e, Some(TrajectoryError::BadTiming { setting: "yaw_rate", value: 0.0 }));
        let fast = SegmentTiming { cruise_speed: 100.0, min_segment: 0.01, ramp_acceleration: 100.0, ..timing };
        let wps = [Waypoint::new(0.0, 0.0, 0.0, 0.0), Waypoint::new(5.0, 0.0, 0.0, 0.0)];
        let e = FlatTrajectory::through(&wps, 3.0, &fast).err();
        assert!(matches!(e, Some(TrajectoryError::TooMuchAcceleration { .. })), "{e:?}");
    }
}
