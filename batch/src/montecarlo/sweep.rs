//! The sensor-noise sweep of `rio montecarlo --noise-scale`: per scale and variant the
//! headline figures (drift, MAE, the NEES test, calibration error, failures), as the table
//! prints them, montecarlo.json holds them (`noise_sweep`) and the plot draws them.

use super::aggregate::{scale_text, variant_name, VariantReport};
use super::stats::Summary;
use rio::Ablation;
use serde::Serialize;
use std::fmt::Write as _;

/// Mean and sample standard deviation of a metric over the successful runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MeanStd {
    pub mean: f64,
    pub std: f64,
}

impl MeanStd {
    fn of(s: Option<Summary>, unit: f64) -> Option<MeanStd> {
        s.map(|s| MeanStd { mean: s.mean * unit, std: s.std * unit })
    }
}

/// One variant at one noise scale.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    pub noise_scale: f64,
    pub variant: Ablation,
    pub ok_runs: usize,
    pub failed_runs: usize,
    pub final_drift_percent: Option<MeanStd>,
    pub mae_norm_m: Option<MeanStd>,
    /// The consistency test's mean over time of the average position NEES (3 if consistent).
    pub average_position_nees: Option<f64>,
    /// Share (0..1) of the common time steps inside `nees_bounds`.
    pub nees_steps_in_bounds: Option<f64>,
    /// The test's two-sided bounds for this scale's M successful runs.
    pub nees_bounds: Option<[f64; 2]>,
    pub calibration_translation_cm: Option<MeanStd>,
    pub calibration_rotation_deg: Option<MeanStd>,
    /// Of each run's final calibration NEES (6 degrees of freedom: 6 if consistent).
    pub calibration_nees: Option<MeanStd>,
}

impl SweepRow {
    pub fn of(v: &VariantReport) -> Self {
        let c = v.nees_consistency.as_ref();
        SweepRow {
            noise_scale: v.noise_scale,
            variant: v.variant,
            ok_runs: v.ok_runs,
            failed_runs: v.failed_runs,
            final_drift_percent: MeanStd::of(v.metrics.final_drift_percent, 1.0),
            mae_norm_m: MeanStd::of(v.metrics.mae_norm_m, 1.0),
            average_position_nees: c.map(|c| c.mean),
            nees_steps_in_bounds: c.map(|c| c.in_bounds),
            nees_bounds: c.map(|c| c.bounds),
            calibration_translation_cm: MeanStd::of(v.metrics.calibration_translation_error_m, 100.0),
            calibration_rotation_deg: MeanStd::of(v.metrics.calibration_rotation_error_deg, 1.0),
            calibration_nees: MeanStd::of(v.metrics.calibration_nees, 1.0),
        }
    }
}

/// One row per variant report, in its order (by scale, then variant).
pub fn sweep_rows(variants: &[VariantReport]) -> Vec<SweepRow> {
    variants.iter().map(SweepRow::of).collect()
}

/// `mean ± std` with `digits` decimals, or `-`.
fn pm(x: Option<MeanStd>, digits: usize) -> String {
    x.map_or("-".to_string(), |m| format!("{:.digits$} ± {:.digits$}", m.mean, m.std))
}

/// The printed sweep table, one line per row.
pub fn format_sweep_table(rows: &[SweepRow]) -> String {
    let mut s = String::from("sensor noise sweep (mean ± std over the successful runs):\n");
    let _ = writeln!(
        s,
        "{:>6}  {:<18}{:>4}{:>7}{:>18}{:>19}{:>10}{:>11}{:>16}{:>16}{:>12}",
        "scale",
        "variant",
        "ok",
        "failed",
        "final drift, %",
        "norm of MAE, m",
        "avg NEES",
        "in bounds",
        "calib. cm",
        "calib. deg",
        "calib. NEES"
    );
    for r in rows {
        let nees = r.average_position_nees.map_or("-".to_string(), |x| format!("{x:.3}"));
        let inside = r.nees_steps_in_bounds.map_or("-".to_string(), |x| format!("{:.1} %", 100.0 * x));
        let calibration_nees = r.calibration_nees.map_or("-".to_string(), |x| format!("{:.2}", x.mean));
        let _ = writeln!(
            s,
            "{:>6}  {:<18}{:>4}{:>7}{:>18}{:>19}{nees:>10}{inside:>11}{:>16}{:>16}{calibration_nees:>12}",
            scale_text(r.noise_scale),
            variant_name(r.variant),
            r.ok_runs,
            r.failed_runs,
            pm(r.final_drift_percent, 3),
            pm(r.mae_norm_m, 4),
            pm(r.calibration_translation_cm, 2),
            pm(r.calibration_rotation_deg, 2),
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::montecarlo::consistency::average_nees_bounds;
    use crate::montecarlo::{aggregate, MonteCarloConfig, RunRecord};
    use rio_eval::Metrics;

    /// A run's metrics with the figures the sweep reports; the rest zero.
    fn metrics(drift: f64, mae: f64, calib_m: f64, calib_deg: f64) -> Metrics {
        Metrics {
            pairs: 10,
            truth_poses: 10,
            estimate_poses: 10,
            duration_s: 1.0,
            distance_m: 1.0,
            mae_x_m: mae,
            mae_y_m: 0.0,
            mae_z_m: 0.0,
            mae_norm_m: mae,
            final_error_m: drift / 100.0,
            final_drift_percent: Some(drift),
            ate_rmse_m: mae,
            ate_rmse_se3_m: mae,
            ate_rmse_4dof_m: mae,
            orientation_rmse_deg: 0.0,
            rpe: Vec::new(),
            nees_position_mean: Some(3.0),
            nees_position_in_95: Some(1.0),
            nees_orientation_mean: Some(3.0),
            nees_orientation_in_95: Some(1.0),
            nees_bounds: [0.2, 9.3],
            calibration_translation_error_m: Some(calib_m),
            calibration_rotation_error_deg: Some(calib_deg),
            calibration_nees: None,
            imu_propagation_us: None,
            radar_scan_ms: None,
            realtime_factor: None,
        }
    }

    fn ok(noise_scale: f64, seed: u64, drift: f64, nees: f64) -> RunRecord {
        RunRecord {
            noise_scale,
            seed,
            variant: Ablation::Full,
            metrics: Some(metrics(drift, drift / 10.0, drift / 100.0, 2.0 * drift)),
            error: None,
            position_nees: vec![(0, nees), (10, nees)],
        }
    }

    #[test]
    fn each_scale_is_aggregated_over_its_own_runs() {
        let config = MonteCarloConfig { runs: 3, noise_scales: vec![0.5, 2.0], ..MonteCarloConfig::default() };
        let failed = RunRecord { metrics: None, error: Some("estimator: diverged".into()), ..ok(2.0, 3, 0.0, 0.0) };
        let records = vec![ok(0.5, 1, 1.0, 2.0), ok(0.5, 2, 2.0, 3.0), ok(0.5, 3, 3.0, 4.0)]
            .into_iter()
            .chain([ok(2.0, 1, 10.0, 30.0), ok(2.0, 2, 20.0, 10.0), failed])
            .collect();
        let report = aggregate(&config, records);
        let [low, high] = report.noise_sweep.as_slice() else { panic!("two rows: {:?}", report.noise_sweep) };

        assert_eq!((low.noise_scale, low.ok_runs, low.failed_runs), (0.5, 3, 0));
        assert_eq!(low.final_drift_percent, Some(MeanStd { mean: 2.0, std: 1.0 }));
        let mae = low.mae_norm_m.unwrap();
        assert!((mae.mean - 0.2).abs() < 1e-12 && (mae.std - 0.1).abs() < 1e-12, "{mae:?}");
        // The calibration translation is reported in cm: 1, 2, 3 cm.
        let cm = low.calibration_translation_cm.unwrap();
        assert!((cm.mean - 2.0).abs() < 1e-12 && (cm.std - 1.0).abs() < 1e-12, "{cm:?}");
        assert_eq!(low.calibration_rotation_deg, Some(MeanStd { mean: 4.0, std: 2.0 }));
        assert_eq!(low.average_position_nees, Some(3.0));
        assert_eq!(low.nees_steps_in_bounds, Some(1.0));
        assert_eq!(low.nees_bounds, Some(average_nees_bounds(0.95, 3, 3)));

        // The failed run is counted and left out; M = 2 gives wider bounds.
        assert_eq!((high.noise_scale, high.ok_runs, high.failed_runs), (2.0, 2, 1));
        let drift = high.final_drift_percent.unwrap();
        assert_eq!(drift.mean, 15.0);
        assert!((drift.std - 50f64.sqrt()).abs() < 1e-12);
        assert_eq!(high.average_position_nees, Some(20.0));
        assert_eq!(high.nees_steps_in_bounds, Some(0.0));
        assert_eq!(high.nees_bounds, Some(average_nees_bounds(0.95, 3, 2)));

        assert_eq!(report.variants.len(), 2);
        assert!(report.is_swept());
        let table = report.format_table();
        assert!(table.contains("sensor noise: the simulator's times 0.5, 2"), "{table}");
        assert!(table.contains("full, noise ×2: 2 ok, 1 failed"), "{table}");
        let row = table.lines().find(|l| l.trim_start().starts_with("2  full")).unwrap_or_else(|| panic!("{table}"));
        assert!(row.contains("15.000 ± 7.071") && row.contains("20.000") && row.contains("0.0 %"), "{row}");
        assert!(table.contains("NEES consistency (full, noise ×0.5): M = 3 runs"), "{table}");
        let csv = report.nees_csv();
        let scales: Vec<&str> = csv.lines().skip(1).filter_map(|l| l.rsplit(',').next()).collect();
        assert_eq!(scales, ["0.5", "0.5", "2", "2"], "{csv}");
    }

    #[test]
    fn one_scale_of_one_prints_no_sweep() {
        let config = MonteCarloConfig { runs: 1, ..MonteCarloConfig::default() };
        let report = aggregate(&config, vec![ok(1.0, 1, 1.0, 3.0)]);
        assert!(!report.is_swept());
        let table = report.format_table();
        assert!(
            !table.contains("sensor noise sweep") && table.contains("NEES consistency (full): M = 1 runs"),
            "{table}"
        );
        assert_eq!(report.noise_sweep.len(), 1);
    }
}
