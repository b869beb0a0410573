//! The aggregates of a Monte Carlo experiment: per variant the summary of every metric over
//! its runs and the NEES consistency test, and how the full estimator compares with each
//! ablation; the printed table and the NEES CSV.

use super::consistency::{consistency, Consistency};
use super::runner::{MonteCarloConfig, RunRecord};
use super::stats::Summary;
use crate::eval::Metrics;
use crate::sim::Scenario;
use rio::Ablation;
use serde::Serialize;
use std::fmt::Write as _;

/// The summary over the successful runs of each reported metric.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MetricSummaries {
    pub final_drift_percent: Option<Summary>,
    pub mae_norm_m: Option<Summary>,
    pub ate_rmse_m: Option<Summary>,
    pub ate_rmse_se3_m: Option<Summary>,
    pub calibration_translation_error_m: Option<Summary>,
    pub calibration_rotation_error_deg: Option<Summary>,
    /// Of each run's time-averaged position NEES.
    pub nees_position_mean: Option<Summary>,
    /// Of each run's time-averaged orientation NEES.
    pub nees_orientation_mean: Option<Summary>,
}

/// (label in the table, value of a run).
type MetricColumn = (&'static str, fn(&Metrics) -> Option<f64>);

/// The metrics in table order.
const METRICS: [MetricColumn; 8] = [
    ("final drift, %", |m| m.final_drift_percent),
    ("MAE norm, m", |m| Some(m.mae_norm_m)),
    ("ATE RMSE, m", |m| Some(m.ate_rmse_m)),
    ("ATE RMSE SE(3), m", |m| Some(m.ate_rmse_se3_m)),
    ("calib. translation err, m", |m| m.calibration_translation_error_m),
    ("calib. rotation err, deg", |m| m.calibration_rotation_error_deg),
    ("position NEES (run mean)", |m| m.nees_position_mean),
    ("orientation NEES (run mean)", |m| m.nees_orientation_mean),
];

impl MetricSummaries {
    fn of(metrics: &[&Metrics]) -> Self {
        let s = |k: usize| Summary::of(&metrics.iter().filter_map(|m| METRICS[k].1(m)).collect::<Vec<_>>());
        MetricSummaries {
            final_drift_percent: s(0),
            mae_norm_m: s(1),
            ate_rmse_m: s(2),
            ate_rmse_se3_m: s(3),
            calibration_translation_error_m: s(4),
            calibration_rotation_error_deg: s(5),
            nees_position_mean: s(6),
            nees_orientation_mean: s(7),
        }
    }

    fn in_order(&self) -> [Option<Summary>; 8] {
        [
            self.final_drift_percent,
            self.mae_norm_m,
            self.ate_rmse_m,
            self.ate_rmse_se3_m,
            self.calibration_translation_error_m,
            self.calibration_rotation_error_deg,
            self.nees_position_mean,
            self.nees_orientation_mean,
        ]
    }
}

/// The aggregates of one estimator variant.
#[derive(Clone, Debug, Serialize)]
pub struct VariantReport {
    pub variant: Ablation,
    pub ok_runs: usize,
    pub failed_runs: usize,
    pub metrics: MetricSummaries,
    /// The consistency test over the successful runs (`None` without common time stamps).
    pub nees_consistency: Option<Consistency>,
}

/// How much better the full estimator is than an ablation: the ablation's mean over the
/// full estimator's mean (> 1: the full estimator is better).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    pub variant: Ablation,
    pub final_drift_ratio: Option<f64>,
    pub mae_norm_ratio: Option<f64>,
}

/// Everything montecarlo.json holds.
#[derive(Clone, Debug, Serialize)]
pub struct MonteCarloReport {
    pub scenario: Scenario,
    pub runs: usize,
    pub seed_start: u64,
    pub confidence: f64,
    pub variants: Vec<VariantReport>,
    /// Against the full estimator, for every other variant (empty without `Full`).
    pub comparisons: Vec<Comparison>,
    /// Per run (seed, variant) metrics.
    pub per_run: Vec<RunRecord>,
}

/// The name of a variant as the command line spells it.
pub fn variant_name(v: Ablation) -> &'static str {
    match v {
        Ablation::Full => "full",
        Ablation::DopplerOnly => "doppler-only",
        Ablation::NoLandmarks => "no-landmarks",
        Ablation::NoTrails => "no-trails",
        Ablation::FixedCalibration => "fixed-calibration",
    }
}

/// Aggregates the records of [`super::run_all`].
pub fn aggregate(config: &MonteCarloConfig, per_run: Vec<RunRecord>) -> MonteCarloReport {
    let variants: Vec<VariantReport> = config
        .variants
        .iter()
        .map(|&variant| {
            let mine: Vec<&RunRecord> = per_run.iter().filter(|r| r.variant == variant).collect();
            let ok: Vec<&RunRecord> = mine.iter().copied().filter(|r| r.metrics.is_some()).collect();
            let metrics: Vec<&Metrics> = ok.iter().filter_map(|r| r.metrics.as_ref()).collect();
            let series: Vec<&[(i64, f64)]> = ok.iter().map(|r| r.position_nees.as_slice()).collect();
            VariantReport {
                variant,
                ok_runs: ok.len(),
                failed_runs: mine.len() - ok.len(),
                metrics: MetricSummaries::of(&metrics),
                nees_consistency: consistency(&series, config.confidence),
            }
        })
        .collect();
    let comparisons = match variants.iter().find(|v| v.variant == Ablation::Full) {
        None => Vec::new(),
        Some(full) => {
            let ratio = |a: Option<Summary>, f: Option<Summary>| match (a, f) {
                (Some(a), Some(f)) if f.mean > 0.0 => Some(a.mean / f.mean),
                _ => None,
            };
            variants
                .iter()
                .filter(|v| v.variant != Ablation::Full)
                .map(|v| Comparison {
                    variant: v.variant,
                    final_drift_ratio: ratio(v.metrics.final_drift_percent, full.metrics.final_drift_percent),
                    mae_norm_ratio: ratio(v.metrics.mae_norm_m, full.metrics.mae_norm_m),
                })
                .collect()
        }
    };
    MonteCarloReport {
        scenario: config.sim.scenario,
        runs: config.runs,
        seed_start: config.seed_start,
        confidence: config.confidence,
        variants,
        comparisons,
        per_run,
    }
}

fn num(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.3e}")
    } else {
        format!("{x:.4}")
    }
}

impl MonteCarloReport {
    /// The printed table: for one variant the mean, std, min, median and max of every metric;
    /// for several, the variants side by side (mean ± std) with the full estimator's ratios.
    pub fn format_table(&self) -> String {
        let mut s = String::new();
        let scenario = match self.scenario {
            Scenario::Mission => "mission",
            Scenario::Random => "random flight",
        };
        let last = self.seed_start.wrapping_add(self.runs.saturating_sub(1) as u64);
        let _ = writeln!(s, "Monte Carlo: {} runs of the {scenario}, seeds {}..={last}", self.runs, self.seed_start);
        for v in &self.variants {
            let _ = writeln!(s, "  {}: {} ok, {} failed", variant_name(v.variant), v.ok_runs, v.failed_runs);
        }
        s.push('\n');
        if let [v] = self.variants.as_slice() {
            let _ =
                writeln!(s, "{:<27}{:>11}{:>11}{:>11}{:>11}{:>11}", "metric", "mean", "std", "min", "median", "max");
            for ((label, _), sum) in METRICS.iter().zip(v.metrics.in_order()) {
                match sum {
                    Some(m) => {
                        let _ = writeln!(
                            s,
                            "{label:<27}{:>11}{:>11}{:>11}{:>11}{:>11}",
                            num(m.mean),
                            num(m.std),
                            num(m.min),
                            num(m.median),
                            num(m.max)
                        );
                    }
                    None => {
                        let _ = writeln!(s, "{label:<27}{:>11}", "-");
                    }
                }
            }
        } else {
            let _ = write!(s, "{:<27}", "metric (mean ± std)");
            for v in &self.variants {
                let _ = write!(s, "{:>22}", variant_name(v.variant));
            }
            s.push('\n');
            for (k, (label, _)) in METRICS.iter().enumerate() {
                let _ = write!(s, "{label:<27}");
                for v in &self.variants {
                    let cell = v.metrics.in_order()[k]
                        .map_or("-".to_string(), |m| format!("{} ± {}", num(m.mean), num(m.std)));
                    let _ = write!(s, "{cell:>22}");
                }
                s.push('\n');
            }
            let _ = write!(s, "{:<27}", "avg NEES steps in bounds");
            for v in &self.variants {
                let cell =
                    v.nees_consistency.as_ref().map_or("-".to_string(), |c| format!("{:.1} %", 100.0 * c.in_bounds));
                let _ = write!(s, "{cell:>22}");
            }
            s.push('\n');
            for (label, pick) in [
                ("full's gain: drift ratio", (|c: &Comparison| c.final_drift_ratio) as fn(&Comparison) -> Option<f64>),
                ("full's gain: MAE ratio", |c: &Comparison| c.mae_norm_ratio),
            ] {
                if self.comparisons.is_empty() {
                    break;
                }
                let _ = write!(s, "{label:<27}");
                for v in &self.variants {
                    let cell = match self.comparisons.iter().find(|c| c.variant == v.variant) {
                        Some(c) => pick(c).map_or("-".to_string(), |r| format!("{r:.2}x")),
                        None => "1.00x".to_string(),
                    };
                    let _ = write!(s, "{cell:>22}");
                }
                s.push('\n');
            }
        }
        s.push('\n');
        for v in &self.variants {
            match &v.nees_consistency {
                Some(c) => {
                    let _ = writeln!(
                        s,
                        "NEES consistency ({}): M = {} runs, {} common steps, average position NEES {:.3} \
                         (3 if consistent), {:.1} % of steps inside the {:.0} % bounds [{:.4}, {:.4}]",
                        variant_name(v.variant),
                        c.runs,
                        c.steps,
                        c.mean,
                        100.0 * c.in_bounds,
                        100.0 * c.confidence,
                        c.bounds[0],
                        c.bounds[1]
                    );
                }
                None => {
                    let _ = writeln!(s, "NEES consistency ({}): no common time steps", variant_name(v.variant));
                }
            }
        }
        s
    }

    /// montecarlo_nees.csv: `variant,time_s,average_nees,lower,upper`, one line per variant
    /// and common time step.
    pub fn nees_csv(&self) -> String {
        let mut s = String::from("variant,time_s,average_nees,lower,upper\n");
        for v in &self.variants {
            if let Some(c) = &v.nees_consistency {
                for (t, e) in &c.series {
                    let _ = writeln!(s, "{},{t:.9},{e},{},{}", variant_name(v.variant), c.bounds[0], c.bounds[1]);
                }
            }
        }
        s
    }
}
