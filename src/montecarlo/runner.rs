//! One seeded simulated run per seed and variant, the seeds run in parallel (rayon).

use crate::eval::{evaluate_with_covariances, from_estimates, nees, EvalOptions, Metrics};
use crate::run::{run, Estimate, Start};
use crate::sim::{matched_estimator_config, simulate, SimConfig};
use rio::{Ablation, RioConfig};
use sensors::StampedPose;
use serde::Serialize;
use std::collections::HashMap;

/// What to run: `runs` simulations of `sim` with seeds `seed_start..seed_start + runs`
/// (the config's own seed is replaced), each estimated with every variant of `variants`.
#[derive(Clone, Debug)]
pub struct MonteCarloConfig {
    pub sim: SimConfig,
    /// Estimator settings; each variant applies its [`RioConfig::ablation`] to them.
    pub estimator: RioConfig,
    pub runs: usize,
    pub seed_start: u64,
    pub variants: Vec<Ablation>,
    /// Two-sided confidence of the NEES consistency test (0.95).
    pub confidence: f64,
    /// Give the estimator the simulated sensors' noise (sim::matched_estimator_config);
    /// otherwise `estimator` is used as it is, told only the radar's aliasing limit if it
    /// has none.
    pub match_sensor_noise: bool,
}

impl Default for MonteCarloConfig {
    fn default() -> Self {
        MonteCarloConfig {
            sim: SimConfig::default(),
            estimator: RioConfig::default(),
            runs: 20,
            seed_start: 1,
            variants: vec![Ablation::Full],
            confidence: 0.95,
            match_sensor_noise: true,
        }
    }
}

/// One run: a seed estimated with one variant.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    pub seed: u64,
    pub variant: Ablation,
    /// The run's metrics against the simulated ground truth (`None` if it failed).
    pub metrics: Option<Metrics>,
    /// Why the run failed, if it did.
    pub error: Option<String>,
    /// (time, ns) and position NEES at every estimate with a ground-truth pose at the same stamp.
    #[serde(skip)]
    pub position_nees: Vec<(i64, f64)>,
}

/// Runs every seed and variant; `jobs` threads (default: rayon's, one per core), calling
/// `progress()` after each (seed, variant) run. Records are ordered by seed, then variant.
pub fn run_all(config: &MonteCarloConfig, jobs: Option<usize>, progress: &(dyn Fn() + Sync)) -> Vec<RunRecord> {
    use rayon::prelude::*;
    let work = || -> Vec<RunRecord> {
        (0..config.runs as u64)
            .into_par_iter()
            .flat_map_iter(|i| run_seed(config, config.seed_start.wrapping_add(i), progress))
            .collect()
    };
    match jobs.map(|j| rayon::ThreadPoolBuilder::new().num_threads(j).build()) {
        Some(Ok(pool)) => pool.install(work),
        // No pool of that size could be built: the global one.
        _ => work(),
    }
}

/// Simulates `seed` once and estimates it with every variant.
pub fn run_seed(config: &MonteCarloConfig, seed: u64, progress: &(dyn Fn() + Sync)) -> Vec<RunRecord> {
    let sim_config = SimConfig { seed, ..config.sim.clone() };
    let failed = |variant, e: String| RunRecord { seed, variant, metrics: None, error: Some(e), position_nees: vec![] };
    let sim = match simulate(&sim_config) {
        Ok(s) => s,
        Err(e) => {
            return config
                .variants
                .iter()
                .map(|&v| {
                    progress();
                    failed(v, format!("simulation: {e}"))
                })
                .collect()
        }
    };
    let records = sim.records();
    let truth = &sim.ground_truth;
    config
        .variants
        .iter()
        .map(|&variant| {
            // As `rio run` does for simulated data.
            let mut estimator = config.estimator.clone().ablation(variant);
            if config.match_sensor_noise {
                estimator = matched_estimator_config(&sim_config, estimator);
            } else if estimator.doppler_unwrap.unambiguous_velocity.is_none() {
                estimator.doppler_unwrap.unambiguous_velocity = Some(sim_config.radar.max_unambiguous_velocity_m_s);
            }
            let start = Start::Rest { reference: truth.first().copied() };
            let result = run(&records, &estimator, &sim.extrinsics, start)
                .map_err(|e| format!("estimator: {e}"))
                .and_then(|out| {
                    let (poses, covariances) = from_estimates(&out.estimates);
                    let options = EvalOptions {
                        calibration: Some((out.final_extrinsics, sim.extrinsics)),
                        nees_confidence: config.confidence,
                        ..EvalOptions::default()
                    };
                    let metrics = evaluate_with_covariances(&poses, truth, &covariances, &options)
                        .map_err(|e| format!("evaluation: {e}"))?;
                    Ok((metrics, position_nees(&out.estimates, truth)))
                });
            progress();
            match result {
                Ok((metrics, position_nees)) => {
                    RunRecord { seed, variant, metrics: Some(metrics), error: None, position_nees }
                }
                Err(e) => failed(variant, e),
            }
        })
        .collect()
}

/// Position NEES of each estimate that has a ground-truth pose at exactly its time stamp
/// (the simulator's ground truth is at the IMU stamps).
pub fn position_nees(estimates: &[Estimate], truth: &[StampedPose]) -> Vec<(i64, f64)> {
    let by_time: HashMap<i64, &StampedPose> = truth.iter().map(|p| (p.t.0, p)).collect();
    estimates
        .iter()
        .filter_map(|e| {
            let g = by_time.get(&e.t.0)?;
            Some((e.t.0, nees::nees(&(e.state.p - g.position), &e.covariance.position)?))
        })
        .collect()
}
