//! The aggregates of a Monte Carlo experiment: per noise scale and variant the summary of
//! every metric over its runs and the NEES consistency test, and how the full estimator
//! compares with each ablation; the printed table and the NEES CSV.

use super::calibration_offset::CalibrationOffset;
use super::consistency::{consistency, Consistency};
use super::runner::{MonteCarloConfig, RunRecord};
use super::stats::Summary;
use super::sweep::{format_sweep_table, sweep_rows, SweepRow};
use crate::EstimatorNoise;
use rio::Ablation;
use rio_eval::Metrics;
use rio_sim::Scenario;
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
    /// Of each run's final calibration NEES (6 degrees of freedom).
    pub calibration_nees: Option<Summary>,
    /// Of each run's time-averaged position NEES.
    pub nees_position_mean: Option<Summary>,
    /// Of each run's time-averaged orientation NEES.
    pub nees_orientation_mean: Option<Summary>,
}

/// (label in the table, value of a run).
type MetricColumn = (&'static str, fn(&Metrics) -> Option<f64>);

/// The metrics in table order.
const METRICS: [MetricColumn; 9] = [
    ("final drift, %", |m| m.final_drift_percent),
    ("MAE norm, m", |m| Some(m.mae_norm_m)),
    ("ATE RMSE, m", |m| Some(m.ate_rmse_m)),
    ("ATE RMSE SE(3), m", |m| Some(m.ate_rmse_se3_m)),
    ("calib. translation err, m", |m| m.calibration_translation_error_m),
    ("calib. rotation err, deg", |m| m.calibration_rotation_error_deg),
    ("calib. NEES (6 DOF)", |m| m.calibration_nees),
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
            calibration_nees: s(6),
            nees_position_mean: s(7),
            nees_orientation_mean: s(8),
        }
    }

    fn in_order(&self) -> [Option<Summary>; 9] {
        [
            self.final_drift_percent,
            self.mae_norm_m,
            self.ate_rmse_m,
            self.ate_rmse_se3_m,
            self.calibration_translation_error_m,
            self.calibration_rotation_error_deg,
            self.calibration_nees,
            self.nees_position_mean,
            self.nees_orientation_mean,
        ]
    }
}

/// The aggregates of one estimator variant at one sensor noise scale.
#[derive(Clone, Debug, Serialize)]
pub struct VariantReport {
    pub noise_scale: f64,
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
    pub noise_scale: f64,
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
    /// The estimator's noise model: "defaults" or "matched to the simulator".
    pub estimator_noise: EstimatorNoise,
    /// The estimator settings file the runs used, if any (set by the command line).
    pub estimator_config: Option<String>,
    /// The simulated sensors' noise scales, in run order.
    pub noise_scales: Vec<f64>,
    pub calibration_offset: Option<CalibrationOffset>,
    /// Per scale, then variant.
    pub variants: Vec<VariantReport>,
    /// Against the full estimator at the same scale, for every other variant (empty without
    /// `Full`).
    pub comparisons: Vec<Comparison>,
    /// The headline figures per scale and variant, in the units of the sweep table.
    pub noise_sweep: Vec<SweepRow>,
    /// Per run (scale, seed, variant) metrics.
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
        Ablation::NoBarometer => "no-barometer",
    }
}

/// Aggregates the records of [`super::run_all`].
pub fn aggregate(config: &MonteCarloConfig, per_run: Vec<RunRecord>) -> MonteCarloReport {
    let variants: Vec<VariantReport> = config
        .noise_scales
        .iter()
        .flat_map(|&scale| config.variants.iter().map(move |&variant| (scale, variant)))
        .map(|(scale, variant)| {
            let mine: Vec<&RunRecord> =
                per_run.iter().filter(|r| r.variant == variant && r.noise_scale == scale).collect();
            variant_report(scale, variant, &mine, config.confidence)
        })
        .collect();
    let comparisons = config.noise_scales.iter().flat_map(|&s| compare(&variants, s)).collect();
    MonteCarloReport {
        scenario: config.sim.scenario,
        runs: config.runs,
        seed_start: config.seed_start,
        confidence: config.confidence,
        estimator_noise: config.estimator_noise,
        estimator_config: None,
        noise_scales: config.noise_scales.clone(),
        calibration_offset: config.calibration_offset,
        noise_sweep: sweep_rows(&variants),
        variants,
        comparisons,
        per_run,
    }
}

/// The aggregates of the records `mine` of one variant at one scale.
fn variant_report(noise_scale: f64, variant: Ablation, mine: &[&RunRecord], confidence: f64) -> VariantReport {
    let ok: Vec<&RunRecord> = mine.iter().copied().filter(|r| r.metrics.is_some()).collect();
    let metrics: Vec<&Metrics> = ok.iter().filter_map(|r| r.metrics.as_ref()).collect();
    let series: Vec<&[(i64, f64)]> = ok.iter().map(|r| r.position_nees.as_slice()).collect();
    VariantReport {
        noise_scale,
        variant,
        ok_runs: ok.len(),
        failed_runs: mine.len() - ok.len(),
        metrics: MetricSummaries::of(&metrics),
        nees_consistency: consistency(&series, confidence),
    }
}

/// The full estimator against every other variant at `scale`.
fn compare(variants: &[VariantReport], scale: f64) -> Vec<Comparison> {
    let at_scale = || variants.iter().filter(move |v| v.noise_scale == scale);
    let Some(full) = at_scale().find(|v| v.variant == Ablation::Full) else {
        return Vec::new();
    };
    let ratio = |a: Option<Summary>, f: Option<Summary>| match (a, f) {
        (Some(a), Some(f)) if f.mean > 0.0 => Some(a.mean / f.mean),
        _ => None,
    };
    at_scale()
        .filter(|v| v.variant != Ablation::Full)
        .map(|v| Comparison {
            noise_scale: scale,
            variant: v.variant,
            final_drift_ratio: ratio(v.metrics.final_drift_percent, full.metrics.final_drift_percent),
            mae_norm_ratio: ratio(v.metrics.mae_norm_m, full.metrics.mae_norm_m),
        })
        .collect()
}

fn num(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-3 || x.abs() >= 1e5) {
        format!("{x:.3e}")
    } else {
        format!("{x:.4}")
    }
}

/// A scale as the tables print it: `0.5`, `1`, `2.25`.
pub fn scale_text(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e6)
}

impl MonteCarloReport {
    /// Whether the simulated sensors' noise is scaled (`--noise-scale` other than 1).
    pub fn is_swept(&self) -> bool {
        self.noise_scales != [1.0]
    }

    /// A variant's name in the tables, with its noise scale when the noise is scaled.
    pub fn label(&self, v: &VariantReport) -> String {
        if self.is_swept() {
            format!("{}, noise ×{}", variant_name(v.variant), scale_text(v.noise_scale))
        } else {
            variant_name(v.variant).to_string()
        }
    }

    /// The printed table: what was run; for one scale and one variant the mean, std, min,
    /// median and max of every metric, for several variants the variants side by side (mean ±
    /// std) with the full estimator's ratios; with scaled noise the sweep table; the NEES
    /// consistency test of every scale and variant.
    pub fn format_table(&self) -> String {
        let mut s = self.format_header();
        if let [_] = self.noise_scales.as_slice() {
            self.format_metric_table(&mut s);
        }
        if self.is_swept() {
            s.push_str(&format_sweep_table(&self.noise_sweep));
        }
        s.push('\n');
        self.format_consistency(&mut s);
        s
    }

    /// What was run, and how many runs of each variant failed.
    fn format_header(&self) -> String {
        let mut s = String::new();
        let scenario = match self.scenario {
            Scenario::Mission => "mission",
            Scenario::Random => "random flight",
        };
        let last = self.seed_start.wrapping_add(self.runs.saturating_sub(1) as u64);
        let _ = writeln!(s, "Monte Carlo: {} runs of the {scenario}, seeds {}..={last}", self.runs, self.seed_start);
        let reference = match self.estimator_noise {
            EstimatorNoise::Defaults => "its own noise settings, told the radar's Doppler limit",
            EstimatorNoise::Matched => "told the simulator's noise: a consistency reference",
        };
        let _ = writeln!(s, "  estimator noise: {} ({reference})", self.estimator_noise);
        if let Some(file) = &self.estimator_config {
            let _ = writeln!(s, "  estimator settings: {file}");
        }
        if self.is_swept() {
            let scales: Vec<String> = self.noise_scales.iter().map(|&x| scale_text(x)).collect();
            let _ = writeln!(s, "  sensor noise: the simulator's times {}", scales.join(", "));
        }
        if let Some(o) = &self.calibration_offset {
            let _ = writeln!(
                s,
                "  initial calibration: {} m and {} deg per axis off the truth, {}",
                o.translation_m,
                o.rotation_deg,
                match o.prior_loosened {
                    true => "the prior loosened to match",
                    false => "the prior as configured",
                }
            );
        }
        for v in &self.variants {
            let _ = writeln!(s, "  {}: {} ok, {} failed", self.label(v), v.ok_runs, v.failed_runs);
        }
        s.push('\n');
        s
    }

    /// The metrics of the variants of a single scale.
    fn format_metric_table(&self, s: &mut String) {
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
    }

    /// The NEES consistency test of every scale and variant, one line each.
    fn format_consistency(&self, s: &mut String) {
        for v in &self.variants {
            match &v.nees_consistency {
                Some(c) => {
                    let _ = writeln!(
                        s,
                        "NEES consistency ({}): M = {} runs, {} common steps, average position NEES {:.3} \
                         (3 if consistent), {:.1} % of steps inside the {:.0} % bounds [{:.4}, {:.4}]",
                        self.label(v),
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
                    let _ = writeln!(s, "NEES consistency ({}): no common time steps", self.label(v));
                }
            }
        }
    }

    /// montecarlo_nees.csv: `variant,time_s,average_nees,lower,upper,noise_scale`, one line
    /// per scale, variant and common time step.
    pub fn nees_csv(&self) -> String {
        let mut s = String::from("variant,time_s,average_nees,lower,upper,noise_scale\n");
        for v in &self.variants {
            if let Some(c) = &v.nees_consistency {
                let (name, scale) = (variant_name(v.variant), scale_text(v.noise_scale));
                for (t, e) in &c.series {
                    let _ = writeln!(s, "{name},{t:.9},{e},{},{},{scale}", c.bounds[0], c.bounds[1]);
                }
            }
        }
        s
    }
}
