//! Running a recording again from the calibration it taught, when the calibration.toml it
//! started from lay outside its prior (docs/rio.md, "A calibration far from its prior").
//!
//! The EKF linearises every update about the current estimate. Started from extrinsics many
//! σ off, its first seconds of Doppler updates are linearised about the wrong rotation: the
//! information they add goes partly into the wrong directions, and the filter can settle
//! confidently wrong (the third-party flight-b, 20° off on one axis, ends 4.4° off in pitch
//! with a σ of 0.4°). The same data run again from the calibration the first run learnt
//! are linearised about a point nearer the truth.
//!
//! Two tests, both against the χ² quantile (6 degrees of freedom) of
//! `calibration.rerun_beyond_probability`: the first run's move, in the prior's σ, says
//! the prior was wrong, and only then does the recording run again; it runs again as long
//! as a run's move, in the σ that run ends with, says its own data rule out its start. A
//! prior loosened to cover a far-off start is not wrong, and its single run stands.

use nalgebra::Vector3;
use rio::config::CalibrationConfig;
use sensors::Extrinsics;

/// How far a run's calibration moved from where it started, measured in σ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationDeparture {
    /// `|t_end − t_start|`, m.
    pub translation_m: f64,
    /// The angle of `R_startᵀ R_end`, degrees.
    pub rotation_deg: f64,
    /// `Σ (Δt_i/σ_t)² + Σ (Δθ_i/σ_θ)²` in the prior's σ per axis.
    pub in_prior: f64,
    /// The same in the σ the run ends with, per axis (the translation along the IMU's
    /// axes, `Δθ = Log(R_startᵀ R_end)` about the radar's, the filter's right
    /// perturbation): χ²-distributed for a consistent filter started at the truth; far
    /// beyond that, the run's own data rule its start out. 0 without the end's σ (the
    /// calibration was not estimated).
    pub in_final: f64,
}

impl CalibrationDeparture {
    /// From `start` to `end`, in `prior`'s σ and in the end's per-axis σ `final_sigmas`
    /// (translation m, rotation rad: `RunOutput::final_extrinsics_sigmas`).
    pub fn between(
        start: &Extrinsics,
        end: &Extrinsics,
        prior: &CalibrationConfig,
        final_sigmas: Option<(Vector3<f64>, Vector3<f64>)>,
    ) -> Self {
        let in_sigmas = |sigmas| rio_eval::metrics::extrinsics_in_sigmas(start, end, &sigmas);
        let prior_sigmas =
            (Vector3::repeat(prior.translation_sigma_m), Vector3::repeat(prior.rotation_sigma_deg.to_radians()));
        // Not estimated, the prior's σ need not be valid (and nothing moved).
        let in_prior = if prior.estimate { in_sigmas(prior_sigmas) } else { 0.0 };
        let in_final = final_sigmas.map_or(0.0, in_sigmas);
        let (translation_m, rotation_deg) = rio_eval::metrics::calibration_error(end, start);
        CalibrationDeparture { translation_m, rotation_deg, in_prior, in_final }
    }
}

/// One run of the recording: the calibration it started from, how far it moved, and the
/// two verdicts at `calibration.rerun_beyond_probability`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationPass {
    pub start: Extrinsics,
    pub departure: CalibrationDeparture,
    /// The move lies beyond the prior: the start was further off than the prior allowed.
    pub beyond_prior: bool,
    /// The move lies beyond the σ the run ends with: its data rule its start out.
    pub ruled_out: bool,
}

impl CalibrationPass {
    /// The run from `start` to `end` (`final_sigmas` the end's), judged by `calibration`.
    pub fn judged(
        start: Extrinsics,
        end: &Extrinsics,
        final_sigmas: Option<(Vector3<f64>, Vector3<f64>)>,
        calibration: &CalibrationConfig,
    ) -> Self {
        let departure = CalibrationDeparture::between(&start, end, calibration, final_sigmas);
        let p = calibration.rerun_beyond_probability;
        // A fixed calibration does not move: both statistics are 0.
        let beyond = |x: f64| p < 1.0 && x > eskf::chi2::quantile_cached(p, 6);
        CalibrationPass {
            start,
            departure,
            beyond_prior: beyond(departure.in_prior),
            ruled_out: beyond(departure.in_final),
        }
    }
}

/// Whether the recording runs again after `passes` (the runs so far, oldest first): the
/// first run found the prior wrong, the latest run's data rule out its start, and fewer
/// than `calibration.max_reruns` runs again have been made.
pub fn run_again(passes: &[CalibrationPass], calibration: &CalibrationConfig) -> bool {
    let (Some(first), Some(last)) = (passes.first(), passes.last()) else { return false };
    first.beyond_prior && (last.ruled_out || passes.len() == 1) && passes.len() <= calibration.max_reruns
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::UnitQuaternion;

    fn moved(dt: Vector3<f64>, yaw_deg: f64) -> (Extrinsics, Extrinsics) {
        let start = Extrinsics {
            translation: Vector3::new(0.1, 0.0, 0.0),
            rotation: UnitQuaternion::from_euler_angles(0.0, 0.7, 0.0),
        };
        let end = Extrinsics {
            translation: start.translation + dt,
            rotation: start.rotation * UnitQuaternion::from_euler_angles(0.0, 0.0, yaw_deg.to_radians()),
        };
        (start, end)
    }

    #[test]
    fn departure_is_measured_in_the_prior_and_in_the_sigmas_the_run_ends_with() {
        let prior = CalibrationConfig::default(); // 5 cm, 3°
        let (start, end) = moved(Vector3::new(0.0, 0.06, -0.08), 6.0);
        // σ at the end: 2 cm on every axis; 1 degree about radar x and y, 3 degrees about z.
        let sigmas = (Vector3::repeat(0.02), Vector3::new(1.0, 1.0, 3.0).map(f64::to_radians));
        let d = CalibrationDeparture::between(&start, &end, &prior, Some(sigmas));
        assert_relative_eq!(d.translation_m, 0.1, epsilon = 1e-12);
        assert_relative_eq!(d.rotation_deg, 6.0, epsilon = 1e-9);
        // (0.1/0.05)² + (6/3)² = 8; (0.06/0.02)² + (0.08/0.02)² + (6/3)² = 29.
        assert_relative_eq!(d.in_prior, 8.0, epsilon = 1e-9);
        assert_relative_eq!(d.in_final, 29.0, epsilon = 1e-9);
        // χ²₆ at 0.999 is 22.5: within the prior, but the run's data rule the start out.
        let pass = CalibrationPass::judged(start, &end, Some(sigmas), &prior);
        assert!(!pass.beyond_prior && pass.ruled_out);
        let never = CalibrationConfig { rerun_beyond_probability: 1.0, ..prior.clone() };
        let pass = CalibrationPass::judged(start, &end, Some(sigmas), &never);
        assert!(!pass.beyond_prior && !pass.ruled_out);
        let fixed = CalibrationConfig { estimate: false, ..prior };
        let pass = CalibrationPass::judged(start, &start, None, &fixed);
        assert_eq!((pass.departure.in_prior, pass.departure.in_final, pass.ruled_out), (0.0, 0.0, false));
    }

    #[test]
    fn the_recording_runs_again_only_after_a_first_run_beyond_its_prior() {
        let calibration = CalibrationConfig::default(); // at most 2 runs again
        let (start, far) = moved(Vector3::new(0.3, 0.3, 0.3), 20.0);
        let sigmas = Some((Vector3::repeat(0.02), Vector3::repeat(1f64.to_radians())));
        let far_off = CalibrationPass::judged(start, &far, sigmas, &calibration);
        let (_, near) = moved(Vector3::new(0.01, 0.0, 0.0), 0.5);
        let settled = CalibrationPass::judged(start, &near, sigmas, &calibration);
        let (_, further) = moved(Vector3::new(0.0, 0.0, 0.1), 5.0);
        let still_moving = CalibrationPass::judged(start, &further, sigmas, &calibration);
        assert!(far_off.beyond_prior && !still_moving.beyond_prior && still_moving.ruled_out && !settled.ruled_out);
        assert!(run_again(&[far_off], &calibration));
        assert!(run_again(&[far_off, still_moving], &calibration));
        assert!(!run_again(&[far_off, settled], &calibration));
        assert!(!run_again(&[far_off, still_moving, still_moving], &calibration), "at most 2 runs again");
        // A first run within its prior stands, whatever its own σ says (a loosened prior).
        assert!(!run_again(&[still_moving], &calibration));
        assert!(!run_again(&[], &calibration));
    }
}
