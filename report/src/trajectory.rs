//! The trajectory: top view (x–y) and position against time, estimate and truth.

use super::chart::{Chart, Panel, Series, AXES, EST, TRUTH};
use super::{decimate, Plot, PlotInputs, MAX_POINTS};

/// Top view (x–y, equal scale) of the estimate and the truth.
pub fn top_view_plot(inputs: &PlotInputs) -> Plot {
    let est: Vec<(f64, f64)> = inputs.run.estimates.iter().map(|e| (e.state.p.x, e.state.p.y)).collect();
    let truth: Vec<(f64, f64)> = inputs.truth.iter().map(|p| (p.position.x, p.position.y)).collect();
    let mut series = Vec::new();
    if !truth.is_empty() {
        series.push(Series::dashed("ground truth", TRUTH, decimate(&truth, MAX_POINTS)));
    }
    series.push(Series::solid("estimate", EST, decimate(&est, MAX_POINTS)));
    let title = "Top view";
    let panel = Panel { y_label: "y [m]".into(), series, equal_aspect: true, ..Panel::default() };
    Plot::new("top_view.svg", Chart::new(title, "x [m]", vec![panel], (800, 700)))
}

/// Position x, y, z against time, estimate and truth.
pub fn position_plot(inputs: &PlotInputs) -> Plot {
    let t0 = inputs.t0();
    let panels = (0..3)
        .map(|k| {
            let est: Vec<(f64, f64)> =
                inputs.run.estimates.iter().map(|e| (e.t.seconds_since(t0), e.state.p[k])).collect();
            let truth: Vec<(f64, f64)> = inputs.truth.iter().map(|p| (p.t.seconds_since(t0), p.position[k])).collect();
            let mut series = Vec::new();
            if !truth.is_empty() {
                series.push(Series::dashed("ground truth", TRUTH, decimate(&truth, MAX_POINTS)));
            }
            series.push(Series::solid("estimate", AXES[k], decimate(&est, MAX_POINTS)));
            Panel { y_label: format!("{} [m]", ["x", "y", "z"][k]), series, ..Panel::default() }
        })
        .collect::<Vec<_>>();
    let title = "Position against time";
    Plot::new("position.svg", Chart::new(title, "time [s]", panels, (900, 0)))
}
