//! Running a recording again from the calibration it taught, when the calibration it was
//! started from lies far outside its prior (docs/rio.md, "A calibration far from its prior").
//!
//! The EKF linearises every update about the current estimate. Started from extrinsics many
//! prior σ off, its first seconds of Doppler updates are linearised about the wrong
//! rotation: the information they add goes partly into the wrong directions, and the
//! filter can settle confidently wrong (the third-party flight-b, 20° off on one axis, ends
//! 4.4° off in pitch with a σ of 0.4°). The same data run again from the calibration the
//! first run learnt are linearised about a point near the truth.

use rio::config::CalibrationConfig;
use sensors::Extrinsics;

/// How far a run's calibration moved from where it started, in its prior's σ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationDeparture {
    /// `|t_end − t_start|`, m.
    pub translation_m: f64,
    /// The angle of `R_startᵀ R_end`, degrees.
    pub rotation_deg: f64,
    /// `|Δt|²/σ_t² + |Δθ|²/σ_θ²` (per-axis prior σ): χ²-distributed with 6 degrees of
    /// freedom when the start was right to within its prior and the data are exact.
    pub statistic: f64,
}

impl CalibrationDeparture {
    /// From `start` to `end`, measured in `prior`'s σ.
    pub fn between(start: &Extrinsics, end: &Extrinsics, prior: &CalibrationConfig) -> Self {
        let translation_m = (end.translation - start.translation).norm();
        let rotation = start.rotation.angle_to(&end.rotation);
        let statistic = (translation_m / prior.translation_sigma_m).powi(2)
            + (rotation / prior.rotation_sigma_deg.to_radians()).powi(2);
        CalibrationDeparture { translation_m, rotation_deg: rotation.to_degrees(), statistic }
    }

    /// Whether the move is beyond the prior at `probability` (`calibration.rerun_beyond_probability`;
    /// 1: never).
    pub fn beyond(&self, probability: f64) -> bool {
        probability < 1.0 && self.statistic > eskf::chi2::quantile_cached(probability, 6)
    }
}

/// One run of the recording: the calibration it started from and how far it moved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationPass {
    pub start: Extrinsics,
    pub departure: CalibrationDeparture,
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn departure_is_measured_in_prior_sigmas() {
        let prior = CalibrationConfig::default(); // 0.05 m, 3°
        let start = Extrinsics {
            translation: Vector3::new(0.1, 0.0, 0.0),
            rotation: UnitQuaternion::from_euler_angles(0.0, 0.7, 0.0),
        };
        let end = Extrinsics {
            translation: start.translation + Vector3::new(0.0, 0.06, -0.08),
            rotation: start.rotation * UnitQuaternion::from_euler_angles(0.0, 0.0, 6f64.to_radians()),
        };
        let d = CalibrationDeparture::between(&start, &end, &prior);
        assert_relative_eq!(d.translation_m, 0.1, epsilon = 1e-12);
        assert_relative_eq!(d.rotation_deg, 6.0, epsilon = 1e-9);
        // (0.1 / 0.05)² + (6 / 3)² = 8: within the prior at 0.999 (22.5), beyond it at 0.75 (7.84).
        assert_relative_eq!(d.statistic, 8.0, epsilon = 1e-9);
        assert!(!d.beyond(0.999) && d.beyond(0.75) && !d.beyond(1.0));
        let same = CalibrationDeparture::between(&start, &start, &prior);
        assert_eq!((same.statistic, same.beyond(0.5)), (0.0, false));
    }
}
