//! Per-scan statistics: points, RANSAC inliers, accepted updates, landmarks, time per scan.

use super::chart::{Chart, Panel, Series, AXES, C_4, C_5, C_X, C_Y, C_Z};
use super::{decimate, Plot, PlotInputs, MAX_POINTS};
use rio::ScanReport;

/// Counts and processing time of every scan against time.
pub fn scans_plot(inputs: &PlotInputs) -> Plot {
    let t0 = inputs.t0();
    let scans = decimate(&inputs.run.scans.iter().collect::<Vec<&ScanReport>>(), MAX_POINTS);
    let line = |name: &str, color, f: &dyn Fn(&ScanReport) -> f64| {
        Series::solid(name, color, scans.iter().map(|s| (s.t.seconds_since(t0), f(s))).collect())
    };
    let panels = vec![
        Panel {
            y_label: "points [-]".into(),
            series: vec![
                line("points in", C_Z, &|s| s.points_in as f64),
                line("RANSAC inliers", C_4, &|s| s.value("ransac_inliers").unwrap_or(0.0)),
            ],
            ..Panel::default()
        },
        Panel {
            y_label: "accepted updates [-]".into(),
            series: stage_names(&scans)
                .into_iter()
                .zip(AXES.into_iter().chain([C_5, C_X, C_Y]).cycle())
                .map(|(name, color)| line(name, color, &|s| s.updates(name).accepted as f64))
                .collect(),
            ..Panel::default()
        },
        Panel {
            y_label: "count [-]".into(),
            series: vec![
                line("landmarks in state", C_X, &|s| s.value("landmarks").unwrap_or(0.0)),
                line("active trails", C_Y, &|s| s.value("active_trails").unwrap_or(0.0)),
            ],
            ..Panel::default()
        },
        Panel {
            y_label: "time per scan [ms]".into(),
            series: vec![line("processing", C_Z, &|s| 1e3 * s.processing_s)],
            ..Panel::default()
        },
    ];
    let title = "Per-scan statistics";
    Plot::new("scans.svg", Chart::new(title, "time [s]", panels, (900, 0)))
}

/// The stages of the first scan, in the order they ran.
fn stage_names(scans: &[&ScanReport]) -> Vec<&'static str> {
    scans.first().map_or(Vec::new(), |s| s.stages.iter().map(|st| st.name).collect())
}
