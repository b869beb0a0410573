//! Errors against the truth: position error per axis with ±3σ, and the position NEES.

use super::chart::{Band, Chart, Panel, Series, AXES, C_Z};
use super::{decimate, Plot, PlotInputs, MAX_POINTS};
use rio_batch::run::{position_errors, Estimate};

/// (time since t0, error, position sigma) of every estimate with a truth pose within 5 ms.
fn matched(inputs: &PlotInputs) -> Vec<(f64, [f64; 3], [f64; 3])> {
    let t0 = inputs.t0();
    let errors = position_errors(&inputs.run.estimates, inputs.truth);
    // `position_errors` keeps the estimates' order; walk both to find each one's sigmas.
    let mut it = inputs.run.estimates.iter();
    let mut out = Vec::with_capacity(errors.len());
    for (t, e) in errors {
        if let Some(est) = it.by_ref().find(|x: &&Estimate| x.t == t) {
            out.push((t.seconds_since(t0), [e.x, e.y, e.z], est.position_sigma()));
        }
    }
    out
}

/// Position error per axis with the filter's ±3σ envelope.
pub fn position_error_plot(inputs: &PlotInputs) -> Plot {
    let m = decimate(&matched(inputs), MAX_POINTS);
    let panels = (0..3)
        .map(|k| {
            let axis = ["x", "y", "z"][k];
            Panel {
                y_label: format!("error {axis} [m]"),
                series: vec![Series::solid(
                    format!("{axis} error"),
                    AXES[k],
                    m.iter().map(|r| (r.0, r.1[k])).collect(),
                )],
                bands: vec![Band {
                    name: "±3σ".into(),
                    color: AXES[k],
                    points: m.iter().map(|r| (r.0, -3.0 * r.2[k], 3.0 * r.2[k])).collect(),
                }],
                ..Panel::default()
            }
        })
        .collect::<Vec<_>>();
    let title = "Position error with ±3σ envelope";
    Plot::new("position_error.svg", Chart::new(title, "time [s]", panels, (900, 0)))
}

/// Position NEES (3 DOF, diagonal covariance) per sample with the two-sided 95 % bounds.
pub fn nees_plot(inputs: &PlotInputs) -> Plot {
    let bounds = rio_eval::nees::chi2_bounds(0.95, 3);
    let samples: Vec<(f64, f64)> = matched(inputs)
        .iter()
        .filter(|r| r.2.iter().all(|s| *s > 0.0))
        .map(|r| (r.0, (0..3).map(|k| (r.1[k] / r.2[k]).powi(2)).sum::<f64>()))
        .filter(|p| p.1.is_finite())
        .collect();
    // Show the bounds and most samples; a few huge values would flatten the rest.
    let mut ys: Vec<f64> = samples.iter().map(|p| p.1).collect();
    ys.sort_by(|a, b| a.total_cmp(b));
    let p98 = ys.get(ys.len().saturating_sub(1) * 98 / 100).copied().unwrap_or(0.0);
    let top = (bounds[1] * 1.6).max(p98 * 1.1).min(bounds[1] * 10.0);
    let inside = samples.iter().filter(|p| p.1 >= bounds[0] && p.1 <= bounds[1]).count();
    let share = if samples.is_empty() { 0.0 } else { 100.0 * inside as f64 / samples.len() as f64 };
    let panel = Panel {
        y_label: "position NEES [-]".into(),
        series: vec![Series::solid(format!("NEES ({share:.1} % inside)"), C_Z, decimate(&samples, MAX_POINTS))],
        hlines: vec![
            (bounds[0], format!("95 % bounds [{:.3}, {:.3}]", bounds[0], bounds[1])),
            (bounds[1], String::new()),
        ],
        y_range: Some((0.0, top)),
        ..Panel::default()
    };
    let title = "Position NEES (3 DOF) with the two-sided 95 % region";
    Plot::new("nees.svg", Chart::new(title, "time [s]", vec![panel], (900, 420)))
}
