//! Running a recording again from the calibration it taught, when the run's own data rule
//! out the calibration it was started from (docs/rio.md, "A calibration far from its prior").
//!
//! The EKF linearises every update about the current estimate. Started from extrinsics many
//! σ off, its first seconds of Doppler updates are linearised about the wrong rotation: the
//! information they add goes partly into the wrong directions, and the filter can settle
//! confidently wrong (the third-party flight-b, 20° off on one axis, ends 4.4° off in pitch
//! with a σ of 0.4°). The same data run again from the calibration the first run learnt
//! are linearised about a point nearer the truth. The test: the start, measured in the σ
//! the run ends with, lies beyond the χ² quantile of `calibration.rerun_beyond_probability`.

use nalgebra::Vector3;
use rio::config::CalibrationConfig;
use sensors::Extrinsics;

/// How far a run's calibration moved from where it started, measured in the σ the run
/// ends with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationDeparture {
    /// `|t_end − t_start|`, m.
    pub translation_m: f64,
    /// The angle of `R_startᵀ R_end`, degrees.
    pub rotation_deg: f64,
    /// The start in the end's σ: `Σ (Δt_i/σ_t,i)² + Σ (Δθ_i/σ_θ,i)²`, the translation along
    /// the IMU's axes, `Δθ = Log(R_startᵀ R_end)` about the radar's (the filter's right
    /// perturbation). χ²-distributed with 6 degrees of freedom for a consistent filter
    /// started at the truth; far beyond that, the run's own data rule its start out.
    pub statistic: f64,
}

impl CalibrationDeparture {
    /// From `start` to `end`, in the end's per-axis σ `sigmas` (translation m, rotation
    /// rad: `RunOutput::final_extrinsics_sigmas`); a statistic of 0 without them (the
    /// calibration was not estimated).
    pub fn between(start: &Extrinsics, end: &Extrinsics, sigmas: Option<(Vector3<f64>, Vector3<f64>)>) -> Self {
        let dt = end.translation - start.translation;
        let dr = (start.rotation.inverse() * end.rotation).scaled_axis();
        let statistic =
            sigmas.map_or(0.0, |(st, sr)| (0..3).map(|i| (dt[i] / st[i]).powi(2) + (dr[i] / sr[i]).powi(2)).sum());
        CalibrationDeparture { translation_m: dt.norm(), rotation_deg: dr.norm().to_degrees(), statistic }
    }

    /// Whether the run's data rule its start out at `probability`
    /// (`calibration.rerun_beyond_probability`; 1: never).
    pub fn beyond(&self, probability: f64) -> bool {
        probability < 1.0 && self.statistic > eskf::chi2::quantile_cached(probability, 6)
    }
}

/// One run of the recording: the calibration it started from and how far it moved.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationPass {
    pub start: Extrinsics,
    pub departure: CalibrationDeparture,
    /// The departure is beyond `calibration.rerun_beyond_probability`: the run's data rule
    /// its start out (whether or not the recording ran again).
    pub ruled_out: bool,
}

impl CalibrationPass {
    /// The run from `start` to `end` (`sigmas` the end's, as [`CalibrationDeparture::between`]),
    /// judged by `calibration`.
    pub fn judged(
        start: Extrinsics,
        end: &Extrinsics,
        sigmas: Option<(Vector3<f64>, Vector3<f64>)>,
        calibration: &CalibrationConfig,
    ) -> Self {
        let departure = CalibrationDeparture::between(&start, end, sigmas);
        let ruled_out = calibration.estimate && departure.beyond(calibration.rerun_beyond_probability);
        CalibrationPass { start, departure, ruled_out }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{UnitQuaternion, Vector3};

    #[test]
    fn departure_is_measured_in_the_sigmas_the_run_ends_with() {
        let start = Extrinsics {
            translation: Vector3::new(0.1, 0.0, 0.0),
            rotation: UnitQuaternion::from_euler_angles(0.0, 0.7, 0.0),
        };
        let end = Extrinsics {
            translation: start.translation + Vector3::new(0.0, 0.06, -0.08),
            rotation: start.rotation * UnitQuaternion::from_euler_angles(0.0, 0.0, 6f64.to_radians()),
        };
        // σ 2 cm on every axis; 1 degree about radar x and y, 3 degrees about radar z.
        let sigmas = (Vector3::repeat(0.02), Vector3::new(1.0, 1.0, 3.0).map(f64::to_radians));
        let d = CalibrationDeparture::between(&start, &end, Some(sigmas));
        assert_relative_eq!(d.translation_m, 0.1, epsilon = 1e-12);
        assert_relative_eq!(d.rotation_deg, 6.0, epsilon = 1e-9);
        // (0.06/0.02)² + (0.08/0.02)² + (6/3)² = 29: beyond χ²₆ at 0.999 (22.5).
        assert_relative_eq!(d.statistic, 29.0, epsilon = 1e-9);
        assert!(d.beyond(0.999) && !d.beyond(1.0));
        let wider = (sigmas.0 * 2.0, sigmas.1 * 2.0);
        assert!(!CalibrationDeparture::between(&start, &end, Some(wider)).beyond(0.999));
        let fixed = CalibrationDeparture::between(&start, &start, None);
        assert_eq!((fixed.statistic, fixed.beyond(0.5)), (0.0, false));
    }
}
