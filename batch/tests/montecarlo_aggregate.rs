//! `rio_batch::montecarlo` on 3 short random flights: the aggregates are the mean and spread of
//! the per-run values, and the NEES consistency test uses the χ²(3M)/M bounds.

use rio_batch::montecarlo::{aggregate, run_all, MonteCarloConfig, MonteCarloReport};
use rio_sim::{Scenario, SimConfig};
use std::sync::atomic::{AtomicUsize, Ordering};

fn short_flights() -> (MonteCarloConfig, MonteCarloReport, usize) {
    let mut sim = SimConfig::scenario(Scenario::Random, 0);
    sim.random_flight.flight_s = 8.0;
    let config = MonteCarloConfig { sim, runs: 3, seed_start: 5, ..MonteCarloConfig::default() };
    let calls = AtomicUsize::new(0);
    let runs = run_all(&config, Some(2), &|| {
        calls.fetch_add(1, Ordering::Relaxed);
    });
    let report = aggregate(&config, runs);
    (config, report, calls.into_inner())
}

fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    (mean, (v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0)).sqrt())
}

#[test]
fn aggregates_are_the_mean_and_spread_of_the_runs_and_nees_bounds_are_chi2() {
    let (config, report, calls) = short_flights();
    assert_eq!(calls, 3);
    assert_eq!(report.per_run.len(), 3);
    let seeds: Vec<u64> = report.per_run.iter().map(|r| r.seed).collect();
    assert_eq!(seeds, vec![5, 6, 7]);
    assert!(report.per_run.iter().all(|r| r.error.is_none()), "{:?}", report.per_run[0].error);
    let metrics: Vec<_> = report.per_run.iter().map(|r| r.metrics.clone().unwrap()).collect();
    let [v] = report.variants.as_slice() else { panic!("one variant") };
    assert_eq!((v.ok_runs, v.failed_runs), (3, 0));

    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    let check = |name: &str, values: Vec<f64>, s: Option<rio_batch::montecarlo::Summary>| {
        let s = s.unwrap_or_else(|| panic!("{name} summarised"));
        let (mean, std) = mean_std(&values);
        let mut sorted = values.clone();
        sorted.sort_by(f64::total_cmp);
        assert_eq!(s.n, 3, "{name}");
        assert!(close(s.mean, mean) && close(s.std, std), "{name}: {s:?} vs {mean} {std}");
        assert_eq!((s.min, s.median, s.max), (sorted[0], sorted[1], sorted[2]), "{name}");
    };
    check("drift", metrics.iter().map(|m| m.final_drift_percent.unwrap()).collect(), v.metrics.final_drift_percent);
    check("mae", metrics.iter().map(|m| m.mae_norm_m).collect(), v.metrics.mae_norm_m);
    check("ate", metrics.iter().map(|m| m.ate_rmse_m).collect(), v.metrics.ate_rmse_m);
    check("ate se3", metrics.iter().map(|m| m.ate_rmse_se3_m).collect(), v.metrics.ate_rmse_se3_m);
    check(
        "calib t",
        metrics.iter().map(|m| m.calibration_translation_error_m.unwrap()).collect(),
        v.metrics.calibration_translation_error_m,
    );
    check(
        "calib r",
        metrics.iter().map(|m| m.calibration_rotation_error_deg.unwrap()).collect(),
        v.metrics.calibration_rotation_error_deg,
    );

    // The consistency test: bounds are χ²(3M) quantiles over M, the series the per-step mean.
    let c = v.nees_consistency.as_ref().expect("common time steps");
    let m = 3;
    assert_eq!(c.runs, m);
    assert_eq!(c.bounds[0], eskf::chi2::quantile(0.025, 3 * m) / m as f64);
    assert_eq!(c.bounds[1], eskf::chi2::quantile(0.975, 3 * m) / m as f64);
    assert!(c.bounds[0] < 3.0 && 3.0 < c.bounds[1]);
    assert!(c.steps > 1000, "{} common steps of an 8 s flight at 200 Hz", c.steps);
    assert_eq!(c.series.len(), c.steps);
    let (t_ns, _) = report.per_run[0].position_nees[report.per_run[0].position_nees.len() / 2];
    let at: Vec<f64> = report
        .per_run
        .iter()
        .map(|r| r.position_nees.iter().find(|(t, _)| *t == t_ns).expect("common stamp").1)
        .collect();
    let (_, avg) = c.series.iter().find(|(t, _)| (*t - t_ns as f64 * 1e-9).abs() < 1e-12).expect("in the series");
    assert!(close(*avg, at.iter().sum::<f64>() / 3.0));
    let inside = c.series.iter().filter(|(_, e)| *e >= c.bounds[0] && *e <= c.bounds[1]).count();
    assert!(close(c.in_bounds, inside as f64 / c.steps as f64));
    let csv = report.nees_csv();
    assert_eq!(csv.lines().count(), c.steps + 1);
    assert!(csv.starts_with("variant,time_s,average_nees,lower,upper,noise_scale\nfull,"));
    // Without a sweep every run and aggregate is at the simulator's own noise (scale 1).
    assert!(csv.lines().skip(1).all(|l| l.ends_with(",1")));
    assert!(report.per_run.iter().all(|r| r.noise_scale == 1.0) && v.noise_scale == 1.0);
    assert_eq!(report.noise_sweep.len(), 1);
    assert_eq!(config.variants.len(), 1);
    assert!(report.format_table().contains("NEES consistency (full): M = 3 runs"));
}
