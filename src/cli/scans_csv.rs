//! scans.csv of a run's output folder: one row per radar scan, what each stage did with it,
//! so a user can see which scans a stage dropped and why (docs/cli.md lists the columns).
//!
//! The columns follow the stages: the scan's own (`t`, `points_in`, `points_kept`), then
//! per stage in the order they ran `{stage}_accepted`, `{stage}_rejected`, `{stage}_ms`
//! and the stage's named figures, then `time_offset_ms`, `time_offset_sigma_ms`, `processing_ms` and each
//! stage's note (`{stage}_note`, quoted text) last.

use super::error::{CliError, CliResult};
use rio::estimator::StageReport;
use rio::ScanReport;
use std::io::Write;
use std::path::Path;

pub const SCANS_FILE: &str = "scans.csv";

/// Writes `scans` to `path`. The first scan's stages set the columns (every scan runs the
/// same stages; a figure a later scan lacks is left empty).
pub fn write_scans_csv(path: &Path, scans: &[ScanReport]) -> CliResult<()> {
    let fail = |e: std::io::Error| CliError::input(format!("{}: cannot write: {e}", path.display()));
    let file = std::fs::File::create(path).map_err(fail)?;
    let mut out = std::io::BufWriter::new(file);
    let layout = Layout::of(scans.first());
    writeln!(out, "{}", layout.header()).map_err(fail)?;
    for s in scans {
        writeln!(out, "{}", layout.row(s)).map_err(fail)?;
    }
    out.flush().map_err(fail)
}

/// The stages and their figure names, in column order.
struct Layout {
    stages: Vec<(&'static str, Vec<&'static str>)>,
}

impl Layout {
    fn of(first: Option<&ScanReport>) -> Self {
        let stages = first.map_or(Vec::new(), |s| {
            s.stages.iter().map(|st| (st.name, st.values.iter().map(|(k, _)| *k).collect())).collect()
        });
        Layout { stages }
    }

    fn header(&self) -> String {
        let mut cols = vec!["t".to_string(), "points_in".into(), "points_kept".into()];
        for (name, keys) in &self.stages {
            cols.extend([format!("{name}_accepted"), format!("{name}_rejected"), format!("{name}_ms")]);
            cols.extend(keys.iter().map(|k| k.to_string()));
        }
        cols.extend(["time_offset_ms".to_string(), "time_offset_sigma_ms".into()]);
        cols.extend(["calibration_axes_held".to_string(), "processing_ms".into()]);
        cols.extend(self.stages.iter().map(|(name, _)| format!("{name}_note")));
        cols.join(",")
    }

    fn row(&self, s: &ScanReport) -> String {
        let mut cells = vec![s.t.to_string(), s.points_in.to_string(), s.preprocess.kept.to_string()];
        for (name, keys) in &self.stages {
            let stage = s.stage(name);
            let updates = s.updates(name);
            cells.extend([updates.accepted.to_string(), updates.rejected.to_string()]);
            cells.push(stage.map_or(String::new(), |st| format!("{:.4}", st.seconds * 1e3)));
            cells.extend(keys.iter().map(|k| stage.and_then(|st| st.value(k)).map_or(String::new(), format_value)));
        }
        cells.extend([
            format!("{:.2}", s.time_offset_s * 1e3),
            format!("{:.2}", s.time_offset_sigma_s * 1e3),
            s.calibration_axes_held.to_string(),
            format!("{:.4}", s.processing_s * 1e3),
        ]);
        cells.extend(self.stages.iter().map(|(name, _)| quoted_note(s.stage(name))));
        cells.join(",")
    }
}

/// Counts as integers, other figures with five significant decimals.
fn format_value(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        format!("{v:.0}")
    } else {
        format!("{v:.5}")
    }
}

/// A note may hold commas: quoted, with inner quotes doubled (RFC 4180).
fn quoted_note(stage: Option<&StageReport>) -> String {
    stage.and_then(|s| s.note.as_deref()).map_or(String::new(), |n| format!("\"{}\"", n.replace('"', "\"\"")))
}
