//! The mission as the vehicle flies it: the default pattern's waypoints
//! ([`MissionConfig::waypoints`]: start, take-off, the pattern twice), a landing approach
//! back above the start, and a descent until the ground stops it. Between waypoints the
//! setpoint follows the same smooth septic segments as the open-loop simulator
//! ([`FlatTrajectory`]), so every step between waypoints is flyable.

use super::controller::Setpoint;
use super::error::FlyConfigError;
use rio_sim::error::Section;
use rio_sim::scenario::{MAX_HORIZONTAL_STEP_M, MAX_VERTICAL_STEP_M};
use rio_sim::{FlatTrajectory, MissionConfig, Waypoint};
use sensors::trajectory::Trajectory;
use serde::{Deserialize, Serialize};

/// How the mission ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LandingConfig {
    /// Height of the last waypoint above the start, from where the vehicle descends, m.
    pub approach_height_m: f64,
    /// Descent speed of the landing, m/s.
    pub descent_speed_m_s: f64,
    /// Landed once the thrust asked for stays below this share of the weight (the ground
    /// carries the rest) for `detect_s`.
    pub landed_thrust_share: f64,
    pub detect_s: f64,
    /// The mission fails if it has not landed this long after the descent began, s.
    pub timeout_s: f64,
    /// On the ground, disarmed, before the recording ends, s.
    pub settle_s: f64,
}

impl Default for LandingConfig {
    fn default() -> Self {
        LandingConfig {
            approach_height_m: 0.3,
            descent_speed_m_s: 0.25,
            landed_thrust_share: 0.6,
            detect_s: 0.3,
            timeout_s: 10.0,
            settle_s: 2.0,
        }
    }
}

impl LandingConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FlyConfigError> {
        let s = Section("landing");
        let h = self.approach_height_m;
        s.check(h > 0.0 && h <= MAX_VERTICAL_STEP_M, "approach_height_m", format!("in (0, {MAX_VERTICAL_STEP_M}]"), h)?;
        let v = self.descent_speed_m_s;
        s.check(v > 0.0 && v <= 1.0, "descent_speed_m_s", "in (0, 1]", v)?;
        let share = self.landed_thrust_share;
        s.check(share > 0.0 && share < 1.0, "landed_thrust_share", "in (0, 1)", share)?;
        for (name, t) in [("detect_s", self.detect_s), ("timeout_s", self.timeout_s), ("settle_s", self.settle_s)] {
            s.check(t.is_finite() && t >= 0.0, name, "non-negative", t)?;
        }
        let longer = format!("longer than detect_s ({} s)", self.detect_s);
        s.check(self.timeout_s > self.detect_s, "timeout_s", longer, self.timeout_s)?;
        Ok(())
    }
}

/// The phase the mission is in at a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Phase {
    /// On the ground before take-off, motors off then idle.
    Ground,
    /// Following the waypoints (take-off included).
    Flying,
    /// Descending from the approach point until landed.
    Landing,
}

/// The waypoints and their smooth setpoint trajectory.
#[derive(Clone, Debug)]
pub struct Mission {
    pub waypoints: Vec<Waypoint>,
    pub trajectory: FlatTrajectory,
    pub landing: LandingConfig,
}

/// Checks the paper's limits between consecutive waypoints (section V-B).
pub fn check_spacing(waypoints: &[Waypoint]) -> Result<(), FlyConfigError> {
    for (i, w) in waypoints.windows(2).enumerate() {
        let d = w[1].position - w[0].position;
        if d.xy().norm() > MAX_HORIZONTAL_STEP_M + 1e-9 || d.z.abs() > MAX_VERTICAL_STEP_M + 1e-9 {
            return Err(FlyConfigError::WaypointStep {
                from: i,
                to: i + 1,
                horizontal_m: d.xy().norm(),
                vertical_m: d.z.abs(),
            });
        }
    }
    Ok(())
}

impl Mission {
    /// The default pattern of `cfg` (flown `cfg.laps` times), then the landing approach.
    pub fn new(cfg: &MissionConfig, landing: &LandingConfig) -> Result<Self, FlyConfigError> {
        cfg.validate()?;
        landing.validate()?;
        let mut waypoints = cfg.waypoints();
        let last = *waypoints.last().ok_or(FlyConfigError::NoWaypoints)?;
        let start = waypoints[0];
        // Back above the start (the pattern ends there), down to the approach height.
        let mut approach = start;
        approach.position.z += landing.approach_height_m;
        approach.yaw = last.yaw;
        if (approach.position - last.position).norm() > 1e-9 {
            waypoints.push(approach);
        }
        check_spacing(&waypoints)?;
        let trajectory =
            FlatTrajectory::through(&waypoints, cfg.rest_s, &rio_sim::scenario::timing(cfg.cruise_speed_m_s))?;
        Ok(Mission { waypoints, trajectory, landing: landing.clone() })
    }

    /// When the vehicle leaves the ground, s.
    pub fn takeoff_time(&self) -> f64 {
        self.trajectory.departure_time()
    }

    /// When the descent begins, s.
    pub fn landing_time(&self) -> f64 {
        self.trajectory.arrival_time()
    }

    /// Latest end of the recording: the landing timed out, s.
    pub fn deadline(&self) -> f64 {
        self.landing_time() + self.landing.timeout_s + self.landing.settle_s
    }

    pub fn phase(&self, t: f64) -> Phase {
        if t < self.takeoff_time() {
            Phase::Ground
        } else if t < self.landing_time() {
            Phase::Flying
        } else {
            Phase::Landing
        }
    }

    /// The setpoint at `t`: the trajectory until the approach point, then a steady descent
    /// through the ground (the ground stops the vehicle; the landing detector disarms it).
    pub fn setpoint(&self, t: f64) -> Setpoint {
        let k = self.trajectory.kinematics(t.min(self.landing_time()));
        // The heading in (-pi, pi]: the controller uses only its sine and cosine.
        let (_, _, yaw) = k.q.euler_angles();
        // Rate about world z (the yaw rate up to the small tilt's coupling).
        let yaw_rate = (k.q * k.w).z;
        let mut sp = Setpoint { p: k.p, v: k.v, a: k.a, yaw, yaw_rate };
        if t > self.landing_time() {
            let down = self.landing.descent_speed_m_s;
            sp.p.z -= down * (t - self.landing_time());
            sp.v = nalgebra::Vector3::new(0.0, 0.0, -down);
            sp.a = nalgebra::Vector3::zeros();
            sp.yaw_rate = 0.0;
        }
        sp
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mission_keeps_the_paper_spacing_and_ends_above_the_start() {
        let m = Mission::new(&MissionConfig::default(), &LandingConfig::default()).unwrap();
        check_spacing(&m.waypoints).unwrap();
        let last = m.waypoints.last().unwrap();
        assert!((last.position - nalgebra::Vector3::new(0.0, 0.0, 0.3)).norm() < 1e-12);
        assert_eq!(m.phase(1.0), Phase::Ground);
        assert_eq!(m.phase(m.takeoff_time() + 1.0), Phase::Flying);
        assert_eq!(m.phase(m.landing_time() + 0.1), Phase::Landing);
        // The descent: 0.25 m/s from the approach point, through the ground.
        let sp = m.setpoint(m.landing_time() + 2.0);
        assert!((sp.p.z - (0.3 - 0.5)).abs() < 1e-9 && (sp.v.z + 0.25).abs() < 1e-12);
        let far = [Waypoint::new(0.0, 0.0, 0.0, 0.0), Waypoint::new(0.5, 0.0, 0.0, 0.0)];
        let e = check_spacing(&far).unwrap_err();
        assert!(matches!(e, FlyConfigError::WaypointStep { from: 0, to: 1, .. }), "{e}");
        assert!(e.to_string().contains("0.500 m horizontally"), "{e}");
        let tall = [Waypoint::new(0.0, 0.0, 0.0, 0.0), Waypoint::new(0.0, 0.0, 1.2, 0.0)];
        assert!(check_spacing(&tall).is_err());
        assert!(Mission::new(
            &MissionConfig::default(),
            &LandingConfig { approach_height_m: 0.0, ..Default::default() }
        )
        .is_err());
    }
}
