//! `rio montecarlo`: many seeded simulated runs in parallel, optionally at several sensor
//! noise scales; prints the aggregate table and writes montecarlo.json, montecarlo_nees.csv
//! and the plots (docs/montecarlo.md).

use super::args::MontecarloArgs;
use super::error::{CliError, CliResult};
use super::output::create_dir;
use super::progress;
use rio::Ablation;
use rio_batch::montecarlo::{aggregate, run_all, MonteCarloConfig};
use rio_batch::EstimatorNoise;
use rio_report::Plot;
use rio_sim::SimConfig;
use std::path::Path;
use std::time::Instant;

pub const JSON_FILE: &str = "montecarlo.json";
pub const NEES_FILE: &str = "montecarlo_nees.csv";

/// The variants of `--ablations`, the full estimator first.
pub const ABLATIONS: [Ablation; 5] =
    [Ablation::Full, Ablation::DopplerOnly, Ablation::NoLandmarks, Ablation::FixedCalibration, Ablation::NoBarometer];

pub fn montecarlo_command(args: &MontecarloArgs) -> CliResult<()> {
    let mut sim = match &args.config {
        Some(path) => {
            SimConfig::from_toml_file(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?
        }
        None => SimConfig::default(),
    };
    if let Some(s) = args.scenario {
        sim.scenario = s.into();
    }
    sim.validate()?;
    if let Some(twice) =
        args.noise_scale.iter().enumerate().find_map(|(i, x)| args.noise_scale[..i].contains(x).then_some(x))
    {
        return Err(CliError::input(format!("--noise-scale: {twice} is given twice")));
    }
    let estimator = match &args.estimator_config {
        Some(path) => super::run::load_config(path)?,
        None => rio::RioConfig::default(),
    };
    let config = MonteCarloConfig {
        sim,
        estimator,
        runs: args.runs as usize,
        seed_start: args.seed_start,
        variants: if args.ablations { ABLATIONS.to_vec() } else { vec![Ablation::Full] },
        estimator_noise: EstimatorNoise::matched_if(args.matched_noise),
        noise_scales: if args.noise_scale.is_empty() { vec![1.0] } else { args.noise_scale.clone() },
        calibration_offset: match args.configured_calibration_prior {
            true => args.calibration_offset.map(|o| o.with_configured_prior()),
            false => args.calibration_offset,
        },
        ..MonteCarloConfig::default()
    };
    create_dir(&args.out)?;

    let began = Instant::now();
    let total = config.noise_scales.len() * config.runs * config.variants.len();
    let bar = progress::bar("runs ", total as u64);
    let runs = run_all(&config, args.jobs.map(|j| j as usize), &|| bar.inc(1));
    bar.finish_and_clear();
    let wall_s = began.elapsed().as_secs_f64();
    let mut report = aggregate(&config, runs);
    report.estimator_config = args.estimator_config.as_ref().map(|p| p.display().to_string());
    if report.variants.iter().all(|v| v.ok_runs == 0) {
        let why = report.per_run.iter().find_map(|r| r.error.clone()).unwrap_or_default();
        return Err(CliError::internal(format!("every run failed (first: {why})")));
    }

    let json =
        serde_json::to_string_pretty(&report).map_err(|e| CliError::internal(format!("montecarlo.json: {e}")))?;
    let write = |name: &str, text: &str| {
        let p = args.out.join(name);
        std::fs::write(&p, text).map_err(|e| CliError::input(format!("{}: cannot write: {e}", p.display())))
    };
    write(JSON_FILE, &format!("{json}\n"))?;
    write(NEES_FILE, &report.nees_csv())?;
    write_plot(&args.out, &rio_report::montecarlo_nees_plot(&report))?;
    if !args.noise_scale.is_empty() {
        write_plot(&args.out, &rio_report::noise_scale_plot(&report))?;
    }
    let failures: String = report
        .per_run
        .iter()
        .filter_map(|r| {
            let at = if report.is_swept() { format!(" at noise ×{}", r.noise_scale) } else { String::new() };
            r.error.as_ref().map(|e| format!("warning: seed {}{at} failed: {e}\n", r.seed))
        })
        .collect();
    super::print_stdout(&format!(
        "{}{failures}\n{} runs in {wall_s:.1} s\noutput: {}\n",
        report.format_table(),
        report.per_run.len(),
        args.out.display()
    ));
    Ok(())
}

/// Writes `plot` into `out` as SVG and PNG.
fn write_plot(out: &Path, plot: &Plot) -> CliResult<()> {
    let write = |name: &str, bytes: &[u8]| {
        let p = out.join(name);
        std::fs::write(&p, bytes).map_err(|e| CliError::input(format!("{}: cannot write: {e}", p.display())))
    };
    write(plot.file, plot.svg.as_bytes())?;
    let png = plot.png().map_err(|e| CliError::internal(format!("{}: {e}", plot.png_file())))?;
    write(&plot.png_file(), &png)
}
