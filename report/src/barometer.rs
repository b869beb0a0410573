//! The barometer against the estimate: what each fused window said of the height (its
//! offset removed) beside the estimated height, and its innovation.

use super::chart::{Chart, Panel, Series, C_4, C_X, C_Z};
use super::{decimate, Plot, PlotInputs, MAX_POINTS};
use rio::estimator::SampleReport;

/// The plot, when the run fused a barometer.
pub fn barometer_plot(inputs: &PlotInputs) -> Option<Plot> {
    let t0 = inputs.t0();
    let windows: Vec<&SampleReport> = inputs
        .run
        .samples
        .iter()
        .filter(|s| s.stage.name == "barometer" && s.stage.value("height_m").is_some())
        .collect();
    if windows.is_empty() {
        return None;
    }
    let windows = decimate(&windows, MAX_POINTS);
    let est = decimate(&inputs.run.estimates, MAX_POINTS);
    let value = |s: &SampleReport, k: &str| s.stage.value(k).unwrap_or(f64::NAN);
    let of = |keep: &dyn Fn(&SampleReport) -> bool, f: &dyn Fn(&SampleReport) -> f64| -> Vec<(f64, f64)> {
        windows.iter().filter(|s| keep(s)).map(|s| (s.t.seconds_since(t0), f(s))).collect()
    };
    let rejected = |s: &SampleReport| s.stage.updates.rejected > 0;
    let baro_height = |s: &SampleReport| value(s, "height_m") - value(s, "offset_m");
    let panels = vec![
        Panel {
            y_label: "height [m]".into(),
            series: vec![
                Series::solid("estimate", C_Z, est.iter().map(|e| (e.t.seconds_since(t0), e.state.p.z)).collect()),
                Series::solid("barometer, offset removed", C_4, of(&|s| !rejected(s), &baro_height)),
            ],
            ..Panel::default()
        },
        Panel {
            y_label: "innovation [σ]".into(),
            series: vec![
                Series::solid("accepted", C_4, of(&|s| !rejected(s), &|s| value(s, "innovation_sigma"))),
                Series::dashed("rejected by the gate", C_X, of(&rejected, &|s| value(s, "innovation_sigma"))),
            ],
            ..Panel::default()
        },
    ];
    let title = "Barometer: height and innovation";
    Some(Plot::new("barometer.svg", Chart::new(title, "time [s]", panels, (900, 0))))
}
