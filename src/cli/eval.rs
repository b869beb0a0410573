//! `rio eval EST GT`: the metrics of an estimated trajectory against ground truth
//! (both TUM files), and metrics.json for `rio run`.

use super::args::EvalArgs;
use super::error::{CliError, CliResult};
use rio_batch::run::RunOutput;
use rio_eval::{evaluate, evaluate_with_covariances, format_table, EvalOptions, Metrics, Timing};
use sensors::{Extrinsics, StampedPose};

/// `rio eval`: prints the table, or with `--json` one JSON object with the metrics.json keys.
pub fn eval_command(args: &EvalArgs) -> CliResult<()> {
    let read = |p: &std::path::Path| sensors::io::read_tum(p).map_err(|e| CliError::input(e.to_string()));
    let (estimate, truth) = (read(&args.estimate)?, read(&args.ground_truth)?);
    let options = EvalOptions { max_time_diff_s: args.max_time_diff, ..EvalOptions::default() };
    let metrics = evaluate(&estimate, &truth, &options)
        .map_err(|e| CliError::input(format!("{} vs {}: {e}", args.estimate.display(), args.ground_truth.display())))?;
    if args.json {
        super::print_stdout(&format!("{}\n", to_json(&metrics)?));
    } else {
        super::print_stdout(&format_table(&metrics));
    }
    Ok(())
}

/// The metrics of a run against ground truth, with NEES from the run's covariances,
/// the calibration error when the true extrinsics are known, and the run's timing.
pub fn run_metrics(
    out: &RunOutput,
    truth: &[StampedPose],
    true_extrinsics: Option<Extrinsics>,
    duration_s: f64,
) -> CliResult<Metrics> {
    let (poses, covariances) = rio_batch::run::estimated_poses(&out.estimates);
    let timing = Timing {
        imu_propagation_us: rio_batch::run::spread_of(&out.timing.imu_propagation, 1e6),
        radar_scan_ms: rio_batch::run::spread_of(&out.timing.radar_scan, 1e3),
        realtime_factor: Some(duration_s / out.wall_s.max(1e-9)),
    };
    let options = EvalOptions {
        calibration: true_extrinsics.map(|t| (out.final_extrinsics, t)),
        calibration_sigmas: out.final_extrinsics_sigmas,
        timing,
        ..EvalOptions::default()
    };
    evaluate_with_covariances(&poses, truth, &covariances, &options)
        .map_err(|e| CliError::input(format!("evaluation: {e}")))
}

pub fn to_json(metrics: &Metrics) -> CliResult<String> {
    serde_json::to_string_pretty(metrics).map_err(|e| CliError::internal(format!("metrics to JSON: {e}")))
}
