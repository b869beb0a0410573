//! The output folder of a run: trajectory.tum, states.csv, scans.csv, one CSV per sensor stage
//! (barometer.csv), calibration.toml and, with
//! ground truth, groundtruth.tum. The reports (summary.txt, later metrics and plots) are
//! written by [`super::reports::write_reports`].

use super::error::{CliError, CliResult};
use rio_batch::run::RunOutput;
use sensors::io::{write_calibration, write_tum, StateRow, StatesCsvWriter};
use sensors::StampedPose;
use std::path::{Path, PathBuf};

pub const TRAJECTORY_FILE: &str = "trajectory.tum";
pub const STATES_FILE: &str = "states.csv";
pub const CALIBRATION_FILE: &str = "calibration.toml";
pub const GROUND_TRUTH_FILE: &str = "groundtruth.tum";

/// states.csv's covariance columns (`var_<name>`): the IMU error state [δp, δθ, δv, δb_a, δb_g].
pub const COVARIANCE_NAMES: [&str; 15] =
    ["px", "py", "pz", "theta_x", "theta_y", "theta_z", "vx", "vy", "vz", "bax", "bay", "baz", "bgx", "bgy", "bgz"];

/// Creates `dir` (and parents) if missing.
pub fn create_dir(dir: &Path) -> CliResult<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("{}: cannot create the folder: {e}", dir.display())))
}

/// Where the ground truth of the output comes from.
pub enum GroundTruth<'a> {
    /// A TUM file to copy as it is (a dataset's groundtruth.tum).
    File(PathBuf),
    /// Poses to write (from a bag, an MCAP or a simulation).
    Poses(&'a [StampedPose]),
}

/// Writes the estimator's files into `dir` (which must exist).
pub fn write_outputs(dir: &Path, out: &RunOutput, ground_truth: Option<GroundTruth>) -> CliResult<()> {
    let poses: Vec<StampedPose> =
        out.estimates.iter().map(|e| StampedPose { t: e.t, position: e.state.p, orientation: e.state.q }).collect();
    write_tum(dir.join(TRAJECTORY_FILE), &poses)?;

    let mut states = StatesCsvWriter::create(dir.join(STATES_FILE), true, &COVARIANCE_NAMES)?;
    for e in &out.estimates {
        states.write(&StateRow {
            t: e.t,
            position: e.state.p,
            velocity: e.state.v,
            orientation: e.state.q,
            accel_bias: e.state.b_a,
            gyro_bias: e.state.b_g,
            extrinsics: Some(e.extrinsics),
            covariance_diagonal: e.imu_variance.to_vec(),
        })?;
    }
    states.finish()?;

    write_calibration(dir.join(CALIBRATION_FILE), &out.final_extrinsics)?;
    super::scans_csv::write_scans_csv(&dir.join(super::scans_csv::SCANS_FILE), &out.scans)?;
    super::samples_csv::write_samples_csv(dir, &out.samples)?;

    let gt_path = dir.join(GROUND_TRUTH_FILE);
    match ground_truth {
        Some(GroundTruth::File(src)) => {
            std::fs::copy(&src, &gt_path).map_err(|e| {
                CliError::input(format!("{}: cannot copy to {}: {e}", src.display(), gt_path.display()))
            })?;
        }
        Some(GroundTruth::Poses(p)) if !p.is_empty() => write_tum(&gt_path, p)?,
        _ => {}
    }
    Ok(())
}
