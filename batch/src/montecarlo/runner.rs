//! One seeded simulated run per noise scale, seed and variant, the seeds run in parallel
//! (rayon).

use super::calibration_offset::CalibrationOffset;
use crate::run::{run, Estimate, RunError, Start};
use crate::EstimatorNoise;
use rio::{Ablation, RioConfig};
use rio_eval::{evaluate_with_covariances, nees, EvalError, EvalOptions, Metrics};
use rio_sim::{scale_sensor_noise, simulate, BadNoiseScale, SimConfig, SimError};
use sensors::StampedPose;
use serde::Serialize;
use std::collections::HashMap;

/// What to run: for every scale of `noise_scales`, `runs` simulations of `sim` with that
/// sensor noise scale and seeds `seed_start..seed_start + runs` (the config's own seed is
/// replaced), each estimated with every variant of `variants`.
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
    /// `estimator`'s own noise settings (the default), or the simulated sensors' noise
    /// (a consistency reference); either way told the radar's aliasing limit.
    pub estimator_noise: EstimatorNoise,
    /// The simulated sensors' noise is `sim`'s times each of these (sim::scale_sensor_noise);
    /// `[1.0]` runs `sim` as it is.
    pub noise_scales: Vec<f64>,
    /// Start the estimator's extrinsics this far off the truth (with the prior loosened to
    /// match, unless the offset keeps it); `None` starts at the truth.
    pub calibration_offset: Option<CalibrationOffset>,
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
            estimator_noise: EstimatorNoise::Defaults,
            noise_scales: vec![1.0],
            calibration_offset: None,
        }
    }
}

/// One run: a seed at one noise scale estimated with one variant.
#[derive(Clone, Debug, Serialize)]
pub struct RunRecord {
    pub noise_scale: f64,
    pub seed: u64,
    pub variant: Ablation,
    /// The run's metrics against the simulated ground truth (`None` if it failed).
    pub metrics: Option<Metrics>,
    /// Why the run failed, if it did (a [`RunFailure`] in words, as montecarlo.json keeps it).
    pub error: Option<String>,
    /// (time, ns) and position NEES at every estimate with a ground-truth pose at the same stamp.
    #[serde(skip)]
    pub position_nees: Vec<(i64, f64)>,
}

/// Why one run failed: the step that failed, and its error.
#[derive(Debug, thiserror::Error)]
pub enum RunFailure {
    /// The noise scale cannot be applied to the simulator's settings.
    #[error(transparent)]
    NoiseScale(#[from] BadNoiseScale),
    /// The simulation failed.
    #[error("simulation: {0}")]
    Simulation(#[from] SimError),
    /// The estimator failed.
    #[error("estimator: {0}")]
    Estimator(#[from] RunError),
    /// The estimate cannot be evaluated against the ground truth.
    #[error("evaluation: {0}")]
    Evaluation(#[from] EvalError),
}

/// Runs every scale, seed and variant; `jobs` threads (default: rayon's, one per core),
/// calling `progress()` after each run. Records are ordered by scale, then seed, then variant.
pub fn run_all(config: &MonteCarloConfig, jobs: Option<usize>, progress: &(dyn Fn() + Sync)) -> Vec<RunRecord> {
    use rayon::prelude::*;
    let work = || -> Vec<RunRecord> {
        let items: Vec<(f64, u64)> = config
            .noise_scales
            .iter()
            .flat_map(|&s| (0..config.runs as u64).map(move |i| (s, config.seed_start.wrapping_add(i))))
            .collect();
        items.into_par_iter().flat_map_iter(|(scale, seed)| run_seed(config, scale, seed, progress)).collect()
    };
    match jobs.map(|j| rayon::ThreadPoolBuilder::new().num_threads(j).build()) {
        Some(Ok(pool)) => pool.install(work),
        // No pool of that size could be built: the global one.
        _ => work(),
    }
}

/// Simulates `seed` once with the sensor noise times `noise_scale` and estimates it with
/// every variant.
pub fn run_seed(
    config: &MonteCarloConfig,
    noise_scale: f64,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Vec<RunRecord> {
    let failed = |variant, e: &RunFailure| RunRecord {
        noise_scale,
        seed,
        variant,
        metrics: None,
        error: Some(e.to_string()),
        position_nees: vec![],
    };
    let fail_all = |e: RunFailure| -> Vec<RunRecord> {
        config
            .variants
            .iter()
            .map(|&v| {
                progress();
                failed(v, &e)
            })
            .collect()
    };
    let sim_config = match scale_sensor_noise(&SimConfig { seed, ..config.sim.clone() }, noise_scale) {
        Ok(c) => c,
        Err(e) => return fail_all(e.into()),
    };
    let sim = match simulate(&sim_config) {
        Ok(s) => s,
        Err(e) => return fail_all(e.into()),
    };
    let records = sim.records();
    let truth = &sim.ground_truth;
    let initial_extrinsics = match &config.calibration_offset {
        Some(offset) => offset.apply(&sim.extrinsics),
        None => sim.extrinsics,
    };
    config
        .variants
        .iter()
        .map(|&variant| {
            // As `rio run` does for simulated data.
            let mut estimator = config.estimator_noise.apply(&sim_config, config.estimator.clone().ablation(variant));
            if let Some(offset) = &config.calibration_offset {
                estimator = offset.loosen_prior(estimator);
            }
            let start = Start::Rest { reference: truth.first().copied() };
            let result =
                run(&records, &estimator, &initial_extrinsics, start).map_err(RunFailure::from).and_then(|out| {
                    let (poses, covariances) = crate::run::estimated_poses(&out.estimates);
                    let options = EvalOptions {
                        calibration: Some((out.final_extrinsics, sim.extrinsics)),
                        calibration_sigmas: out.final_extrinsics_sigmas,
                        nees_confidence: config.confidence,
                        ..EvalOptions::default()
                    };
                    let metrics = evaluate_with_covariances(&poses, truth, &covariances, &options)?;
                    Ok((metrics, position_nees(&out.estimates, truth)))
                });
            progress();
            match result {
                Ok((metrics, position_nees)) => {
                    RunRecord { noise_scale, seed, variant, metrics: Some(metrics), error: None, position_nees }
                }
                Err(e) => failed(variant, &e),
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
