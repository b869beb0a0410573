//! The flights: the paper's closed-loop mission (a 3D loop of waypoints flown
//! twice) and random smooth flights from a seed. Both start at rest at the
//! origin with identity orientation and end hovering.

use super::error::{Section, SimConfigError};
use super::flat_trajectory::{FlatTrajectory, SegmentTiming, Waypoint};
use super::rng::SimRng;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// The paper's waypoint limits (section V-B): between consecutive waypoints.
pub const MAX_HORIZONTAL_STEP_M: f64 = 0.45;
pub const MAX_VERTICAL_STEP_M: f64 = 1.0;

/// Which flight to simulate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scenario {
    /// [`MissionConfig`]: the built-in closed-loop mission.
    #[default]
    Mission,
    /// [`RandomFlightConfig`]: a random smooth flight from the seed.
    Random,
}

/// The built-in mission: take off vertically from the start, then fly a rounded
/// rectangle with altitude and yaw swinging once per lap, `laps` times, and hover.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MissionConfig {
    /// At rest before take-off, s.
    pub rest_s: f64,
    /// Hover at the end, s.
    pub hover_s: f64,
    /// Loop altitude above the start, m.
    pub altitude_m: f64,
    /// Loop extent along world x and y, m.
    pub loop_size_m: [f64; 2],
    /// How far the loop reaches behind the start (towards -x), m. The start lies on the
    /// loop's -y edge, which the drone first flies towards +x.
    pub loop_back_m: f64,
    /// Corner radius of the loop, m.
    pub corner_radius_m: f64,
    /// Altitude swing (amplitude of a sine per lap), m.
    pub altitude_swing_m: f64,
    /// Yaw swing (amplitude of a sine per lap), deg.
    pub yaw_swing_deg: f64,
    /// Laps of the loop.
    pub laps: u32,
    /// Waypoint spacing along the loop, m (at most 0.45 m, the paper's limit).
    pub waypoint_spacing_m: f64,
    /// Speed between waypoints, m/s.
    pub cruise_speed_m_s: f64,
}

impl Default for MissionConfig {
    fn default() -> Self {
        MissionConfig {
            rest_s: 3.0,
            hover_s: 4.0,
            altitude_m: 0.8,
            loop_size_m: [5.0, 2.5],
            loop_back_m: 1.5,
            corner_radius_m: 0.8,
            altitude_swing_m: 0.3,
            yaw_swing_deg: 35.0,
            laps: 2,
            waypoint_spacing_m: 0.4,
            cruise_speed_m_s: 0.5,
        }
    }
}

/// A random flight: a random walk of waypoints (heading, altitude and yaw each
/// wandering) inside a box, after a vertical take-off from the start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RandomFlightConfig {
    /// At rest before take-off, s.
    pub rest_s: f64,
    /// Hover at the end, s.
    pub hover_s: f64,
    /// Flight time between take-off and hover (approximate), s.
    pub flight_s: f64,
    /// The flight stays inside this box (world frame), m; it must contain the start's
    /// horizontal position.
    pub bounds_min_m: [f64; 3],
    pub bounds_max_m: [f64; 3],
    /// Waypoint spacing, m (at most 0.45 m).
    pub waypoint_spacing_m: f64,
    /// Speed between waypoints, m/s.
    pub cruise_speed_m_s: f64,
    /// Heading change per waypoint (1 sigma; correlated over about 7 waypoints), deg.
    pub turn_sigma_deg: f64,
    /// Altitude change per waypoint (1 sigma; correlated likewise), m.
    pub climb_sigma_m: f64,
    /// Yaw change per waypoint (1 sigma; correlated likewise), deg.
    pub yaw_sigma_deg: f64,
    /// Yaw stays within +-this, deg.
    pub yaw_max_deg: f64,
}

impl Default for RandomFlightConfig {
    fn default() -> Self {
        RandomFlightConfig {
            rest_s: 3.0,
            hover_s: 4.0,
            flight_s: 60.0,
            bounds_min_m: [-2.5, -1.5, 0.3],
            bounds_max_m: [4.5, 3.5, 1.3],
            waypoint_spacing_m: 0.4,
            cruise_speed_m_s: 0.6,
            turn_sigma_deg: 10.0,
            climb_sigma_m: 0.04,
            yaw_sigma_deg: 4.0,
            yaw_max_deg: 90.0,
        }
    }
}

/// A flight and how long to record it.
#[derive(Clone, Debug)]
pub struct Flight {
    pub trajectory: FlatTrajectory,
    /// Rest, flight and hover, s.
    pub duration_s: f64,
}

/// The segment timing of every flight: the open-loop scenarios' and `rio fly`'s.
pub fn timing(cruise_speed: f64) -> SegmentTiming {
    SegmentTiming {
        cruise_speed,
        yaw_rate: 0.5,
        min_segment: 0.3,
        ramp_acceleration: 0.15,
        stop_turn: 35f64.to_radians(),
    }
}

fn check_common(s: Section, rest: f64, hover: f64, spacing: f64, speed: f64) -> Result<(), SimConfigError> {
    s.check(rest.is_finite() && rest >= 0.0, "rest_s", "non-negative", rest)?;
    s.check(hover.is_finite() && hover >= 0.0, "hover_s", "non-negative", hover)?;
    let ok = spacing > 0.0 && spacing <= MAX_HORIZONTAL_STEP_M;
    s.check(ok, "waypoint_spacing_m", format!("in (0, {MAX_HORIZONTAL_STEP_M}]"), spacing)?;
    s.check(speed > 0.0 && speed <= 3.0, "cruise_speed_m_s", "in (0, 3]", speed)
}

impl MissionConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let s = Section("mission");
        check_common(s, self.rest_s, self.hover_s, self.waypoint_spacing_m, self.cruise_speed_m_s)?;
        let [w, h] = self.loop_size_m;
        let r = self.corner_radius_m;
        s.check(r > 0.0, "corner_radius_m", "positive", r)?;
        s.check_rule(
            w >= 2.0 * r && h >= 2.0 * r && w.is_finite() && h.is_finite(),
            "the loop must be at least two corner radii wide and deep (loop_size_m against corner_radius_m)",
        )?;
        let back = self.loop_back_m;
        let edge = format!("in [{r}, {}] (the start on the loop's straight edge)", w - r);
        s.check(back >= r && back <= w - r, "loop_back_m", edge, back)?;
        let alt = self.altitude_m;
        let one_step = format!("in (0, {MAX_VERTICAL_STEP_M}] (one take-off waypoint)");
        s.check(alt > 0.0 && alt <= MAX_VERTICAL_STEP_M, "altitude_m", one_step, alt)?;
        s.check(self.altitude_swing_m.abs() <= 1.0, "altitude_swing_m", "within +-1 m", self.altitude_swing_m)?;
        s.check(self.yaw_swing_deg.abs() <= 180.0, "yaw_swing_deg", "within +-180 deg", self.yaw_swing_deg)?;
        s.check((1..=20).contains(&self.laps), "laps", "in 1..=20", self.laps as f64)
    }

    /// Length of one lap (horizontal), m.
    pub fn lap_length(&self) -> f64 {
        let [w, h] = self.loop_size_m;
        let r = self.corner_radius_m;
        2.0 * (w + h) - 8.0 * r + TAU * r
    }

    /// Horizontal position at arc length `s` along the loop from the start.
    fn loop_point(&self, s: f64) -> (f64, f64) {
        let [w, h] = self.loop_size_m;
        let r = self.corner_radius_m;
        let (x0, x1) = (-self.loop_back_m, w - self.loop_back_m);
        let (sw, sh, arc) = (w - 2.0 * r, h - 2.0 * r, FRAC_PI_2 * r);
        // Arc length from the bottom edge's first tangent point (x0 + r, 0).
        let mut u = (s + self.loop_back_m - r).rem_euclid(self.lap_length());
        // Straight edges and corner arcs in order, counter-clockwise.
        let pieces: [(f64, &LoopPiece<'_>); 8] = [
            (sw, &|u| (x0 + r + u, 0.0)),
            (arc, &|u| corner(x1 - r, r, -FRAC_PI_2 + u / r, r)),
            (sh, &|u| (x1, r + u)),
            (arc, &|u| corner(x1 - r, h - r, u / r, r)),
            (sw, &|u| (x1 - r - u, h)),
            (arc, &|u| corner(x0 + r, h - r, FRAC_PI_2 + u / r, r)),
            (sh, &|u| (x0, h - r - u)),
            (arc, &|u| corner(x0 + r, r, PI + u / r, r)),
        ];
        for (len, f) in pieces {
            if u <= len {
                return f(u);
            }
            u -= len;
        }
        (x0 + r, 0.0)
    }

    /// The setpoints: start, take-off, then evenly spaced along the laps.
    pub fn waypoints(&self) -> Vec<Waypoint> {
        let lap = self.lap_length();
        let total = lap * self.laps as f64;
        let n = (total / self.waypoint_spacing_m).ceil() as usize;
        let mut wps = vec![Waypoint::new(0.0, 0.0, 0.0, 0.0), Waypoint::new(0.0, 0.0, self.altitude_m, 0.0)];
        // The take-off waypoint is the loop's start (s = 0).
        for k in 1..=n {
            let s = total * k as f64 / n as f64;
            let (x, y) = self.loop_point(s);
            let phase = (TAU * s / lap).sin();
            let z = self.altitude_m + self.altitude_swing_m * phase;
            wps.push(Waypoint::new(x, y, z, self.yaw_swing_deg.to_radians() * phase));
        }
        wps
    }

    /// The flight of the settings (validated first).
    pub fn flight(&self) -> Result<Flight, SimConfigError> {
        self.validate()?;
        let trajectory = FlatTrajectory::through(&self.waypoints(), self.rest_s, &timing(self.cruise_speed_m_s))?;
        Ok(Flight { duration_s: trajectory.arrival_time() + self.hover_s, trajectory })
    }
}

/// A piece of the loop: arc length into the piece to horizontal position.
type LoopPiece<'a> = dyn Fn(f64) -> (f64, f64) + 'a;

fn corner(cx: f64, cy: f64, angle: f64, r: f64) -> (f64, f64) {
    (cx + r * angle.cos(), cy + r * angle.sin())
}

impl RandomFlightConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let s = Section("random flight");
        check_common(s, self.rest_s, self.hover_s, self.waypoint_spacing_m, self.cruise_speed_m_s)?;
        s.check(self.flight_s > 0.0 && self.flight_s <= 3600.0, "flight_s", "in (0, 3600]", self.flight_s)?;
        let (lo, hi) = (self.bounds_min_m, self.bounds_max_m);
        let margin = 2.0 * self.waypoint_spacing_m;
        s.check_rule(
            (0..3).all(|i| lo[i].is_finite() && hi[i].is_finite() && hi[i] > lo[i])
                && hi[0] - lo[0] >= 2.0 * margin
                && hi[1] - lo[1] >= 2.0 * margin,
            "the bounds (bounds_min_m, bounds_max_m) must be a box at least four waypoint spacings wide",
        )?;
        let sp = self.waypoint_spacing_m;
        s.check_rule(
            lo[0] + sp <= 0.0 && hi[0] - sp >= 0.0 && lo[1] + sp <= 0.0 && hi[1] - sp >= 0.0,
            "the start (x = y = 0) must be a waypoint spacing inside the bounds (bounds_min_m, bounds_max_m)",
        )?;
        s.check_rule(
            lo[2] > 0.0 && lo[2] <= MAX_VERTICAL_STEP_M && hi[2] <= 3.0,
            "the altitude bounds (bounds_min_m z, bounds_max_m z) must start above the start, within 1 m, \
             and end below 3 m",
        )?;
        for (name, x) in [
            ("turn_sigma_deg", self.turn_sigma_deg),
            ("yaw_sigma_deg", self.yaw_sigma_deg),
            ("yaw_max_deg", self.yaw_max_deg),
            ("climb_sigma_m", self.climb_sigma_m),
        ] {
            s.check(x.is_finite() && x >= 0.0, name, "non-negative", x)?;
        }
        s.check(self.climb_sigma_m <= 0.5, "climb_sigma_m", "at most 0.5 m", self.climb_sigma_m)
    }

    /// The random walk of setpoints for `seed`.
    pub fn waypoints(&self, seed: u64) -> Vec<Waypoint> {
        let mut rng = SimRng::new(seed);
        let (lo, hi) = (self.bounds_min_m, self.bounds_max_m);
        let step = self.waypoint_spacing_m;
        // Keep a margin so that the smooth path between waypoints stays inside too.
        let (xmin, xmax, ymin, ymax) = (lo[0] + step, hi[0] - step, lo[1] + step, hi[1] - step);
        let (cx, cy) = ((xmin + xmax) / 2.0, (ymin + ymax) / 2.0);
        // The take-off is one waypoint, so its climb obeys the vertical step limit.
        let mut z = rng.uniform_in(lo[2], hi[2].min(MAX_VERTICAL_STEP_M));
        let mut heading = rng.uniform_in(-PI, PI);
        let (mut x, mut y, mut yaw) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut wps = vec![Waypoint::new(0.0, 0.0, 0.0, 0.0), Waypoint::new(0.0, 0.0, z, 0.0)];
        let steps = (self.flight_s * self.cruise_speed_m_s / step).ceil() as usize;
        let yaw_max = self.yaw_max_deg.to_radians();
        // Turn rate, climb and yaw change per waypoint are AR(1) processes (memory
        // MEMORY per step): the path bends smoothly instead of zigzagging, which a
        // smooth interpolation would turn into acceleration spikes.
        const MEMORY: f64 = 0.85;
        let innovation = (1.0 - MEMORY * MEMORY).sqrt();
        let max_turn = 20f64.to_radians();
        let (mut turn, mut climb, mut yaw_step) = (0.0_f64, 0.0_f64, 0.0_f64);
        for _ in 0..steps {
            // Steer back towards the middle within 1.5 m of the box's edge.
            let edge = (x - xmin).min(xmax - x).min(y - ymin).min(ymax - y);
            let pull = 0.2 * (1.0 - edge / 1.5).clamp(0.0, 1.0);
            let to_middle = wrap_angle((cy - y).atan2(cx - x) - heading);
            turn = MEMORY * turn + innovation * self.turn_sigma_deg.to_radians() * rng.normal();
            heading += (turn + pull * to_middle).clamp(-max_turn, max_turn);
            // At the edge keep turning inwards (full-length steps keep the timing even);
            // if even that fails, head for the middle: a sharp turn, where the flight stops.
            let inside = |h: f64| {
                let (nx, ny) = (x + step * h.cos(), y + step * h.sin());
                (xmin..=xmax).contains(&nx) && (ymin..=ymax).contains(&ny)
            };
            let side = if to_middle >= 0.0 { 1.0 } else { -1.0 };
            match (0..6).map(|k| heading + side * max_turn * k as f64).find(|&h| inside(h)) {
                Some(h) => heading = h,
                None => heading = (cy - y).atan2(cx - x),
            }
            x = (x + step * heading.cos()).clamp(xmin, xmax);
            y = (y + step * heading.sin()).clamp(ymin, ymax);
            climb = MEMORY * climb + innovation * self.climb_sigma_m * rng.normal();
            let next_z = reflect(z + climb, lo[2], hi[2]);
            if next_z != z + climb {
                climb = -climb;
            }
            z = next_z;
            yaw_step = MEMORY * yaw_step + innovation * self.yaw_sigma_deg.to_radians() * rng.normal();
            let next_yaw = reflect(yaw + yaw_step, -yaw_max, yaw_max);
            if next_yaw != yaw + yaw_step {
                yaw_step = -yaw_step;
            }
            yaw = next_yaw;
            wps.push(Waypoint::new(x, y, z, yaw));
        }
        wps
    }

    /// The flight of the settings for `seed` (validated first).
    pub fn flight(&self, seed: u64) -> Result<Flight, SimConfigError> {
        self.validate()?;
        let trajectory = FlatTrajectory::through(&self.waypoints(seed), self.rest_s, &timing(self.cruise_speed_m_s))?;
        Ok(Flight { duration_s: trajectory.arrival_time() + self.hover_s, trajectory })
    }
}

/// An angle in [-pi, pi).
fn wrap_angle(a: f64) -> f64 {
    (a + PI).rem_euclid(TAU) - PI
}

/// Folds `x` back into [lo, hi] at the edges.
fn reflect(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        (2.0 * lo - x).min(hi)
    } else if x > hi {
        (2.0 * hi - x).max(lo)
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensors::trajectory::Trajectory;

    fn check_steps(wps: &[Waypoint]) {
        for w in wps.windows(2) {
            let d = w[1].position - w[0].position;
            assert!(d.xy().norm() <= MAX_HORIZONTAL_STEP_M + 1e-9, "horizontal step {}", d.xy().norm());
            assert!(d.z.abs() <= MAX_VERTICAL_STEP_M + 1e-9, "vertical step {}", d.z);
        }
    }

    #[test]
    fn mission_loop_is_closed_continuous_and_about_28_m() {
        let m = MissionConfig::default();
        let wps = m.waypoints();
        check_steps(&wps);
        let end = wps.last().unwrap();
        assert!((end.position - nalgebra::Vector3::new(0.0, 0.0, m.altitude_m)).norm() < 1e-9, "ends above the start");
        let flight = m.flight().unwrap();
        let len = flight.trajectory.path_length();
        assert!((26.0..30.0).contains(&len), "mission length {len} m");
        assert!((60.0..90.0).contains(&flight.duration_s), "mission duration {} s", flight.duration_s);
        let k = flight.trajectory.kinematics(flight.duration_s);
        assert!(k.v.norm() < 1e-12, "hovering at the end");
        let a = flight.trajectory.max_acceleration();
        assert!(a < 1.0, "a gentle flight: peak acceleration {a} m/s^2");
    }

    #[test]
    fn random_flights_respect_the_waypoint_limits_and_bounds() {
        let cfg = RandomFlightConfig::default();
        for seed in 0..5 {
            let wps = cfg.waypoints(seed);
            check_steps(&wps);
            for w in &wps[1..] {
                for i in 0..3 {
                    assert!(w.position[i] >= cfg.bounds_min_m[i] - 1e-9 && w.position[i] <= cfg.bounds_max_m[i] + 1e-9);
                }
            }
            assert_eq!(wps, cfg.waypoints(seed));
            let a = cfg.flight(seed).unwrap().trajectory.max_acceleration();
            assert!(a < 1.5, "seed {seed}: peak acceleration {a} m/s^2");
        }
        assert_ne!(cfg.waypoints(1), cfg.waypoints(2));
    }

    #[test]
    fn bad_flights_are_errors() {
        let e = MissionConfig { waypoint_spacing_m: 0.6, ..Default::default() }.flight().unwrap_err();
        assert!(matches!(e, SimConfigError::OutOfRange { setting: "waypoint_spacing_m", value: 0.6, .. }), "{e}");
        let e = MissionConfig { loop_back_m: 10.0, ..Default::default() }.flight().unwrap_err();
        assert!(matches!(e, SimConfigError::OutOfRange { section: "mission", setting: "loop_back_m", .. }), "{e}");
        let e = RandomFlightConfig { bounds_min_m: [1.0, 1.0, 0.3], ..Default::default() }.flight(1).unwrap_err();
        assert!(matches!(e, SimConfigError::Inconsistent { section: "random flight", .. }), "{e}");
    }
}
