//! The reports of a run, written into its output folder after the estimator's files.
//!
//! summary.txt (the printed summary table), metrics.json (eval/src/) when there is ground
//! truth, and the plots (*.svg, *.png) with report.html (report/src/).

use super::error::{CliError, CliResult};
use std::path::Path;

pub const SUMMARY_FILE: &str = "summary.txt";

/// What the reports are made from.
pub struct ReportInputs<'a> {
    /// The summary table, as printed.
    pub summary: &'a str,
    /// The metrics, when there is ground truth.
    pub metrics: Option<&'a rio_eval::Metrics>,
    /// The run, its ground truth (empty when none) and the true extrinsics, for the plots
    /// and report.html (report/src/).
    pub plots: Option<rio_report::PlotInputs<'a>>,
}

/// Writes every report that exists into `out_dir` (which must exist).
pub fn write_reports(out_dir: &Path, inputs: &ReportInputs) -> CliResult<()> {
    let path = out_dir.join(SUMMARY_FILE);
    std::fs::write(&path, inputs.summary)
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", path.display())))?;
    if let Some(m) = inputs.metrics {
        let path = out_dir.join(METRICS_FILE);
        std::fs::write(&path, super::eval::to_json(m)?)
            .map_err(|e| CliError::input(format!("{}: cannot write: {e}", path.display())))?;
    }
    if let Some(p) = &inputs.plots {
        rio_report::write_report(out_dir, p, inputs.summary, inputs.metrics)
            .map_err(|e| CliError::input(format!("{}: cannot write the report: {e}", out_dir.display())))?;
    }
    Ok(())
}

/// The metrics against ground truth (docs/evaluation.md).
pub const METRICS_FILE: &str = "metrics.json";
