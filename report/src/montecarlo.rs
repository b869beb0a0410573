//! The Monte Carlo consistency plot: the average position NEES over the runs against time,
//! per variant (and noise scale), with the two-sided bounds of the test (docs/montecarlo.md).

use super::chart::{Chart, Panel, Series, C_4, C_5, C_X, C_Y, C_Z};
use super::{decimate, Plot, MAX_POINTS};
use rio_batch::montecarlo::MonteCarloReport;

/// The file `rio montecarlo` writes it to (and `.png` beside it).
pub const MONTECARLO_NEES_FILE: &str = "montecarlo_nees.svg";

/// The average NEES of every variant (at every noise scale) with a consistency test, and the
/// bounds of the first (all share M when no run failed).
pub fn montecarlo_nees_plot(report: &MonteCarloReport) -> Plot {
    let colors = [C_Z, C_X, C_Y, C_4, C_5];
    let tested: Vec<_> = report.variants.iter().filter_map(|v| Some((v, v.nees_consistency.as_ref()?))).collect();
    let series = tested
        .iter()
        .zip(colors.iter().cycle())
        .map(|((v, c), color)| {
            let name = format!("{} ({:.0} % inside, mean {:.2})", report.label(v), 100.0 * c.in_bounds, c.mean);
            Series::solid(name, *color, decimate(&c.series, MAX_POINTS))
        })
        .collect::<Vec<_>>();
    let (hlines, top) = match tested.first() {
        Some((_, c)) => {
            let peak = tested.iter().flat_map(|(_, c)| c.series.iter().map(|p| p.1)).fold(0.0, f64::max);
            let label = format!("95 % bounds for M = {}: [{:.3}, {:.3}]", c.runs, c.bounds[0], c.bounds[1]);
            (vec![(c.bounds[0], label), (c.bounds[1], String::new())], (c.bounds[1] * 1.5).max(peak * 1.05))
        }
        None => (Vec::new(), 6.0),
    };
    let panel = Panel {
        y_label: "average position NEES [-]".into(),
        series,
        hlines,
        y_range: Some((0.0, top)),
        ..Panel::default()
    };
    let title = format!("Average position NEES over {} runs (3 if consistent)", report.runs);
    Plot::new(MONTECARLO_NEES_FILE, Chart::new(title, "time [s]", vec![panel], (900, 460)))
}
