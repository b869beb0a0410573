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
                line("RANSAC inliers", C_4, &|s| s.ransac_inliers as f64),
            ],
            ..Panel::default()
        },
        Panel {
            y_label: "accepted updates [-]".into(),
            series: vec![
                line("Doppler", AXES[0], &|s| s.doppler.accepted as f64),
                line("trail", AXES[1], &|s| s.trail.accepted as f64),
                line("landmark", C_5, &|s| s.landmark.accepted as f64),
            ],
            ..Panel::default()
        },
        Panel {
            y_label: "count [-]".into(),
            series: vec![
                line("landmarks in state", C_X, &|s| s.landmarks as f64),
                line("active trails", C_Y, &|s| s.active_trails as f64),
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
