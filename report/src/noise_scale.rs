//! The noise-sweep plot of `rio montecarlo --noise-scale`: final drift, norm of MAE, the
//! average position NEES with the test's bounds, and the calibration error, against the
//! sensor noise scale, one curve per variant (docs/montecarlo.md).

use super::chart::{Band, Chart, Panel, Series, C_4, C_5, C_X, C_Y, C_Z};
use super::Plot;
use plotters::style::RGBColor;
use rio::Ablation;
use rio_batch::montecarlo::aggregate::{scale_text, variant_name};
use rio_batch::montecarlo::sweep::{MeanStd, SweepRow};
use rio_batch::montecarlo::MonteCarloReport;

/// The file `rio montecarlo --noise-scale` writes it to (and `.png` beside it).
pub const MONTECARLO_NOISE_SCALE_FILE: &str = "montecarlo_noise_scale.svg";

const COLORS: [RGBColor; 5] = [C_Z, C_X, C_Y, C_4, C_5];

/// The rows of each variant, in the report's order.
fn by_variant(rows: &[SweepRow]) -> Vec<(Ablation, Vec<&SweepRow>)> {
    let mut out: Vec<(Ablation, Vec<&SweepRow>)> = Vec::new();
    for r in rows {
        match out.iter_mut().find(|(v, _)| *v == r.variant) {
            Some((_, mine)) => mine.push(r),
            None => out.push((r.variant, vec![r])),
        }
    }
    out
}

/// A mean ± std metric: the mean as a line with dots, the spread as a band.
fn spread_panel(y_label: &str, groups: &[(Ablation, Vec<&SweepRow>)], pick: fn(&SweepRow) -> Option<MeanStd>) -> Panel {
    let mut panel = Panel { y_label: y_label.into(), legend_upper_left: true, ..Panel::default() };
    for ((variant, rows), color) in groups.iter().zip(COLORS.iter().cycle()) {
        let values: Vec<(f64, MeanStd)> = rows.iter().filter_map(|r| Some((r.noise_scale, pick(r)?))).collect();
        let name = variant_name(*variant);
        panel
            .series
            .push(Series::solid(name, *color, values.iter().map(|(x, m)| (*x, m.mean)).collect()).with_markers());
        panel.bands.push(Band {
            name: format!("{name} ± std"),
            color: *color,
            points: values.iter().map(|(x, m)| (*x, m.mean - m.std, m.mean + m.std)).collect(),
        });
    }
    panel
}

/// The average position NEES per variant (its legend gives the share of steps inside the
/// bounds at each scale) and the bounds: one pair of lines if every scale has the same M,
/// else the bounds of each scale.
fn nees_panel(groups: &[(Ablation, Vec<&SweepRow>)]) -> Panel {
    let mut panel = Panel { y_label: "average position NEES [-]".into(), legend_upper_left: true, ..Panel::default() };
    for ((variant, rows), color) in groups.iter().zip(COLORS.iter().cycle()) {
        let inside: Vec<String> = rows
            .iter()
            .map(|r| r.nees_steps_in_bounds.map_or("-".to_string(), |x| format!("{:.0}", 100.0 * x)))
            .collect();
        let name = format!("{} ({} % of steps inside)", variant_name(*variant), inside.join(", "));
        let points = rows.iter().filter_map(|r| Some((r.noise_scale, r.average_position_nees?))).collect();
        panel.series.push(Series::solid(name, *color, points).with_markers());
    }
    let bounds: Vec<(f64, usize, [f64; 2])> = groups
        .iter()
        .flat_map(|(_, rows)| rows.iter().filter_map(|r| Some((r.noise_scale, r.ok_runs, r.nees_bounds?))))
        .collect();
    let grey = RGBColor(120, 120, 120);
    match bounds.first() {
        Some(&(_, m, b)) if bounds.iter().all(|&(_, other, _)| other == m) => {
            let label = format!("95 % bounds for M = {m}: [{:.3}, {:.3}]", b[0], b[1]);
            panel.hlines = vec![(b[0], label), (b[1], String::new())];
        }
        Some(_) => {
            // Failed runs make M differ between scales: each scale has its own bounds.
            let first = &groups[0].1;
            let at = |k: usize| first.iter().filter_map(|r| Some((r.noise_scale, r.nees_bounds?[k]))).collect();
            panel.series.push(Series::dashed("95 % bounds (lower)", grey, at(0)));
            panel.series.push(Series::dashed("95 % bounds (upper)", grey, at(1)));
        }
        None => {}
    }
    panel
}

/// Calibration error: translation in cm (solid) and rotation in degrees (dashed).
fn calibration_panel(groups: &[(Ablation, Vec<&SweepRow>)]) -> Panel {
    let mut panel =
        Panel { y_label: "calibration error [cm | deg]".into(), legend_upper_left: true, ..Panel::default() };
    for ((variant, rows), color) in groups.iter().zip(COLORS.iter().cycle()) {
        let mean = |pick: fn(&SweepRow) -> Option<MeanStd>| -> Vec<(f64, f64)> {
            rows.iter().filter_map(|r| Some((r.noise_scale, pick(r)?.mean))).collect()
        };
        let name = variant_name(*variant);
        panel.series.push(
            Series::solid(format!("{name}: translation, cm"), *color, mean(|r| r.calibration_translation_cm))
                .with_markers(),
        );
        panel.series.push(
            Series::dashed(format!("{name}: rotation, deg"), *color, mean(|r| r.calibration_rotation_deg))
                .with_markers(),
        );
    }
    panel
}

/// The four panels against the noise scale.
pub fn noise_scale_plot(report: &MonteCarloReport) -> Plot {
    let groups = by_variant(&report.noise_sweep);
    let panels = vec![
        spread_panel("final drift [%]", &groups, |r| r.final_drift_percent),
        spread_panel("norm of MAE [m]", &groups, |r| r.mae_norm_m),
        nees_panel(&groups),
        calibration_panel(&groups),
    ];
    let scales: Vec<String> = report.noise_scales.iter().map(|&x| scale_text(x)).collect();
    let title = format!(
        "{} runs per noise scale ({}), estimator noise: {}",
        report.runs,
        scales.join(", "),
        report.estimator_noise
    );
    let x_label = "sensor noise scale (x the simulator's noise) [-]";
    Plot::new(MONTECARLO_NOISE_SCALE_FILE, Chart::new(title, x_label, panels, (900, 0)))
}
