//! `rio montecarlo --calibration-offset M,DEG`: every run starts the estimator's extrinsics
//! off the truth, as rio/tests/integration/calibration_convergence.rs does, so the calibration error of a
//! noise sweep shows whether online calibration converges (docs/montecarlo.md).

use nalgebra::{UnitQuaternion, Vector3};
use rio::RioConfig;
use sensors::Extrinsics;
use serde::Serialize;

/// How far off the truth the estimator's initial extrinsics are: `translation_m` metres on
/// every axis and `rotation_deg` degrees about every axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationOffset {
    pub translation_m: f64,
    pub rotation_deg: f64,
    /// The calibration prior loosened to the offset, as a user who knows their calibration
    /// is that uncertain sets it (the default); false keeps the configured prior, as for a
    /// user who does not know calibration.toml is off (`rio run` then runs again from the
    /// calibration learnt: rio_batch::rerun).
    pub prior_loosened: bool,
}

/// An offset that is not two finite, non-negative numbers (or a rotation of 90° or more,
/// beyond which the per-axis Euler angles no longer describe a small error).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BadCalibrationOffset {
    #[error("'{0}' is not M,DEG (metres and degrees per axis, e.g. 0.4,20)")]
    Syntax(String),
    #[error("calibration offset {0} m must be finite and in [0, 10]")]
    Translation(f64),
    #[error("calibration offset {0} deg must be finite and in [0, 90)")]
    Rotation(f64),
}

impl CalibrationOffset {
    pub fn new(translation_m: f64, rotation_deg: f64) -> Result<Self, BadCalibrationOffset> {
        if !(translation_m.is_finite() && (0.0..=10.0).contains(&translation_m)) {
            return Err(BadCalibrationOffset::Translation(translation_m));
        }
        if !(rotation_deg.is_finite() && (0.0..90.0).contains(&rotation_deg)) {
            return Err(BadCalibrationOffset::Rotation(rotation_deg));
        }
        Ok(CalibrationOffset { translation_m, rotation_deg, prior_loosened: true })
    }

    /// The same offset with the configured calibration prior kept.
    pub fn with_configured_prior(self) -> Self {
        CalibrationOffset { prior_loosened: false, ..self }
    }

    /// The truth moved by the offset, in the direction of rio/tests/integration/calibration_convergence.rs:
    /// translation `t − (M, M, M)`, rotation `R(DEG, DEG, DEG) · R_IR` with `R(roll, pitch,
    /// yaw)` nalgebra's Euler angles, so every axis and the coupling between them is off.
    pub fn apply(&self, truth: &Extrinsics) -> Extrinsics {
        let m = self.translation_m;
        let off = self.rotation_deg.to_radians();
        Extrinsics {
            translation: truth.translation - Vector3::new(m, m, m),
            rotation: UnitQuaternion::from_euler_angles(off, off, off) * truth.rotation,
        }
    }

    /// `config` with its calibration prior loosened to the offset (σ = M and DEG per axis, as
    /// the convergence test sets it), never tightened below the configured σ; `config` as it
    /// is where the prior is kept.
    pub fn loosen_prior(&self, mut config: RioConfig) -> RioConfig {
        if !self.prior_loosened {
            return config;
        }
        let c = &mut config.calibration;
        c.translation_sigma_m = c.translation_sigma_m.max(self.translation_m);
        c.rotation_sigma_deg = c.rotation_sigma_deg.max(self.rotation_deg);
        config
    }
}

impl std::str::FromStr for CalibrationOffset {
    type Err = BadCalibrationOffset;

    /// `M,DEG`, e.g. `0.4,20`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || BadCalibrationOffset::Syntax(s.to_string());
        let (m, deg) = s.split_once(',').ok_or_else(syntax)?;
        let number = |x: &str| x.trim().parse::<f64>().map_err(|_| syntax());
        CalibrationOffset::new(number(m)?, number(deg)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_moves_the_truth_as_the_convergence_test() {
        let o: CalibrationOffset = "0.4, 20".parse().unwrap();
        assert_eq!(o, CalibrationOffset { translation_m: 0.4, rotation_deg: 20.0, prior_loosened: true });
        let truth = Extrinsics { translation: Vector3::new(0.1, 0.0, -0.05), rotation: UnitQuaternion::identity() };
        let start = o.apply(&truth);
        assert!((start.translation - Vector3::new(-0.3, -0.4, -0.45)).norm() < 1e-12);
        let (r, p, y) = start.rotation.euler_angles();
        for a in [r, p, y] {
            assert!((a.to_degrees() - 20.0).abs() < 1e-9, "{a}");
        }
        for bad in ["0.4", "a,b", "-1,2", "0.1,90", "0.1,nan", ""] {
            assert!(bad.parse::<CalibrationOffset>().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_prior_is_loosened_never_tightened() {
        let loose = CalibrationOffset::new(0.4, 20.0).unwrap().loosen_prior(RioConfig::default());
        assert_eq!((loose.calibration.translation_sigma_m, loose.calibration.rotation_sigma_deg), (0.4, 20.0));
        let d = RioConfig::default().calibration;
        let small = CalibrationOffset::new(0.0, 0.0).unwrap().loosen_prior(RioConfig::default());
        assert_eq!(
            (small.calibration.translation_sigma_m, small.calibration.rotation_sigma_deg),
            (d.translation_sigma_m, d.rotation_sigma_deg)
        );
        let kept =
            CalibrationOffset::new(0.4, 20.0).unwrap().with_configured_prior().loosen_prior(RioConfig::default());
        assert_eq!(kept.calibration, d);
    }
}
