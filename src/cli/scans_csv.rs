//! scans.csv of a run's output folder: one row per radar scan, what each stage did with it,
//! so a user can see which scans a stage dropped and why (docs/cli.md lists the columns).

use super::error::{CliError, CliResult};
use rio::ScanReport;
use std::io::Write;
use std::path::Path;

pub const SCANS_FILE: &str = "scans.csv";

const HEADER: &str = "t,points_in,points_kept,ransac_inliers,static_points,doppler_scale,\
doppler_nis,doppler_accepted,doppler_rejected,trail_accepted,trail_rejected,landmark_accepted,landmark_rejected,\
landmarks,promoted,retired,learnt_doppler_sigma,learnt_angle_scale,time_offset_ms,processing_ms,ransac_failure";

/// Writes `scans` to `path`.
pub fn write_scans_csv(path: &Path, scans: &[ScanReport]) -> CliResult<()> {
    let fail = |e: std::io::Error| CliError::input(format!("{}: cannot write: {e}", path.display()));
    let file = std::fs::File::create(path).map_err(fail)?;
    let mut out = std::io::BufWriter::new(file);
    writeln!(out, "{HEADER}").map_err(fail)?;
    for s in scans {
        writeln!(out, "{}", row(s)).map_err(fail)?;
    }
    out.flush().map_err(fail)
}

fn row(s: &ScanReport) -> String {
    // A failure message may hold commas: quoted, with inner quotes doubled (RFC 4180).
    let failure = s.ransac_failure.as_deref().map_or(String::new(), |f| format!("\"{}\"", f.replace('"', "\"\"")));
    format!(
        "{},{},{},{},{},{:.4},{:.3},{},{},{},{},{},{},{},{},{},{:.5},{:.4},{:.2},{:.4},{}",
        s.t,
        s.points_in,
        s.preprocess.kept,
        s.ransac_inliers,
        s.static_points,
        s.doppler_scale,
        s.doppler_nis,
        s.doppler.accepted,
        s.doppler.rejected,
        s.trail.accepted,
        s.trail.rejected,
        s.landmark.accepted,
        s.landmark.rejected,
        s.landmarks,
        s.promoted,
        s.retired,
        s.learnt_doppler_sigma,
        s.learnt_angle_scale,
        s.time_offset_s * 1e3,
        s.processing_s * 1e3,
        failure
    )
}
