//! Convergence of the radar-to-IMU extrinsics.

use super::chart::{Chart, Panel, Series, AXES, C_5, TRUTH};
use super::{decimate, Plot, PlotInputs, MAX_POINTS};
use eskf::so3;

/// Translation per axis (cm) and rotation angle error (deg) against time; against the
/// truth when known, else the rotation's change from the first estimate.
pub fn extrinsics_plot(inputs: &PlotInputs) -> Plot {
    let t0 = inputs.t0();
    let est = decimate(&inputs.run.estimates, MAX_POINTS);
    let span = match (est.first(), est.last()) {
        (Some(a), Some(b)) => (a.t.seconds_since(t0), b.t.seconds_since(t0)),
        _ => (0.0, 1.0),
    };
    let mut panels: Vec<Panel> = (0..3)
        .map(|k| {
            let axis = ["x", "y", "z"][k];
            let mut series = vec![Series::solid(
                "estimate",
                AXES[k],
                est.iter().map(|e| (e.t.seconds_since(t0), 100.0 * e.extrinsics.translation[k])).collect(),
            )];
            if let Some(t) = inputs.true_extrinsics {
                let v = 100.0 * t.translation[k];
                series.push(Series::dashed("truth", TRUTH, vec![(span.0, v), (span.1, v)]));
            }
            Panel { y_label: format!("translation {axis} [cm]"), series, ..Panel::default() }
        })
        .collect();
    let (reference, label, name) = match (inputs.true_extrinsics, est.first()) {
        (Some(t), _) => (Some(t.rotation), "rotation error [deg]", "angle of R_trueᵀ R_est"),
        (None, Some(e)) => (Some(e.extrinsics.rotation), "rotation change [deg]", "angle from the first estimate"),
        (None, None) => (None, "rotation error [deg]", "rotation"),
    };
    let rot: Vec<(f64, f64)> = match reference {
        Some(r) => est
            .iter()
            .map(|e| (e.t.seconds_since(t0), so3::log(&(r.inverse() * e.extrinsics.rotation)).norm().to_degrees()))
            .collect(),
        None => Vec::new(),
    };
    panels.push(Panel { y_label: label.into(), series: vec![Series::solid(name, C_5, rot)], ..Panel::default() });
    let title = "Radar-to-IMU extrinsics against time";
    Plot::new("extrinsics.svg", Chart::new(title, "time [s]", panels, (900, 0)))
}
