//! `rio montecarlo`: many seeded simulated runs in parallel; prints the aggregate table and
//! writes montecarlo.json and montecarlo_nees.csv (docs/montecarlo.md).

use super::args::MontecarloArgs;
use super::error::{CliError, CliResult};
use super::output::create_dir;
use super::progress;
use rio::Ablation;
use rio_cli::montecarlo::{aggregate, run_all, MonteCarloConfig};
use rio_cli::sim::SimConfig;
use std::time::Instant;

pub const JSON_FILE: &str = "montecarlo.json";
pub const NEES_FILE: &str = "montecarlo_nees.csv";

/// The variants of `--ablations`, the full estimator first.
pub const ABLATIONS: [Ablation; 4] =
    [Ablation::Full, Ablation::DopplerOnly, Ablation::NoLandmarks, Ablation::FixedCalibration];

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
        match_sensor_noise: args.estimator_config.is_none(),
        ..MonteCarloConfig::default()
    };
    create_dir(&args.out)?;

    let began = Instant::now();
    let bar = progress::bar("runs ", (config.runs * config.variants.len()) as u64);
    let runs = run_all(&config, args.jobs.map(|j| j as usize), &|| bar.inc(1));
    bar.finish_and_clear();
    let wall_s = began.elapsed().as_secs_f64();
    let report = aggregate(&config, runs);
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
    let plot = rio_cli::report::montecarlo_nees_plot(&report);
    write(rio_cli::report::MONTECARLO_NEES_FILE, &plot.svg)?;
    let png = plot.png().map_err(|e| CliError::internal(format!("{}: {e}", plot.png_file())))?;
    let png_path = args.out.join(plot.png_file());
    std::fs::write(&png_path, png)
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", png_path.display())))?;
    let failures: String = report
        .per_run
        .iter()
        .filter_map(|r| r.error.as_ref().map(|e| format!("warning: seed {} failed: {e}\n", r.seed)))
        .collect();
    super::print_stdout(&format!(
        "{}{failures}\n{} runs in {wall_s:.1} s\noutput: {}\n",
        report.format_table(),
        report.per_run.len(),
        args.out.display()
    ));
    Ok(())
}
