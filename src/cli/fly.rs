//! `rio fly`: closed-loop simulated missions with the estimator as the only observer;
//! prints the table and writes the output folder (docs/fly.md).

use super::error::{CliError, CliResult};
use super::output::create_dir;
use super::progress;
use clap::Args;
use rio_batch::EstimatorNoise;
use rio_fly::metrics::format_table;
use rio_fly::report::{report_html, write_file, write_mission};
use rio_fly::{fly, mission_metrics, FaultConfig, FlyConfig};
use rio_sim::SimConfig;
use std::path::PathBuf;

pub const FLY_EXAMPLES: &str = "\
Examples:
  rio fly                                  3 missions, seeds 1..=3, 10 % scans dropped, faults on
  rio fly --missions 5 --seed 10 --out flights
  rio fly --drop-rate 0.3 --burst-rate 0.1
  rio fly --no-faults                      every scan on time, IMU on its grid
  rio fly --matched-noise                  the estimator told the simulated sensors' noise

The estimator runs on its defaults (RioConfig::default()), told only the simulated radar's
Doppler aliasing limit, as a user who does not know their sensors' noise would run it.

Exit codes: 0 every mission completed, 1 a mission crashed or did not land, 2 bad options.";

/// Where `rio fly` writes by default.
pub const DEFAULT_FLY_OUT: &str = "rio-fly";
pub const JSON_FILE: &str = "fly.json";
pub const SUMMARY_FILE: &str = "summary.txt";
pub const REPORT_FILE: &str = "report.html";

/// Options of `rio fly`.
#[derive(Debug, Args)]
pub struct FlyArgs {
    /// Number of missions (seeds SEED, SEED + 1, ...).
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub missions: u64,
    /// Seed of the first mission (world, sensor noise and faults).
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed: u64,
    /// Output folder (created if missing; files in it are overwritten).
    #[arg(long, value_name = "DIR", default_value = DEFAULT_FLY_OUT)]
    pub out: PathBuf,
    /// Share of radar scans dropped at random, in [0, 1).
    #[arg(long, value_name = "P", default_value_t = 0.1)]
    pub drop_rate: f64,
    /// Bursts of dropped scans per second (each 0.3-1 s long).
    #[arg(long, value_name = "HZ", default_value_t = 1.0 / 30.0)]
    pub burst_rate: f64,
    /// IMU interval jitter, standard deviation as a share of the 5 ms interval, in [0, 0.15].
    #[arg(long, value_name = "SHARE", default_value_t = 0.1)]
    pub imu_jitter: f64,
    /// Largest delay of a scan on its way to the estimator, ms (uniform from 10 ms).
    #[arg(long, value_name = "MS", default_value_t = 60.0)]
    pub max_delay_ms: f64,
    /// Probability of a processing stall that delays a scan by 200 ms more (beyond the
    /// estimator's 100 ms horizon: the scan is discarded).
    #[arg(long, value_name = "P", default_value_t = 0.01)]
    pub stall_rate: f64,
    /// No faults at all (overrides the five options above).
    #[arg(long)]
    pub no_faults: bool,
    /// Wall-time budget of the estimator per scan, ms: a scan about to overrun it skips its
    /// trail, then its landmark updates (rio::OnlineEstimator). Makes the results depend on
    /// this machine's speed. Default: no budget.
    #[arg(long, value_name = "MS")]
    pub scan_budget_ms: Option<f64>,
    /// Simulator settings, a TOML file of SimConfig (world, radar, IMU, mission pattern),
    /// as `rio simulate --config`.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Give the estimator the simulated sensors' noise levels in place of its defaults: the
    /// consistency reference, not what a user gets.
    #[arg(long)]
    pub matched_noise: bool,
}

impl FlyArgs {
    fn fault_config(&self) -> CliResult<FaultConfig> {
        if self.no_faults {
            return Ok(FaultConfig::none());
        }
        let max_delay = self.max_delay_ms / 1e3;
        let base = FaultConfig::default();
        let faults = FaultConfig {
            drop_rate: self.drop_rate,
            burst_rate_hz: self.burst_rate,
            imu_jitter: self.imu_jitter,
            scan_delay_s: [base.scan_delay_s[0].min(max_delay), max_delay],
            delay_spike_probability: self.stall_rate,
            ..base
        };
        faults.validate().map_err(CliError::input)?;
        Ok(faults)
    }
}

/// The command line that reproduces this run (for the report).
fn command_line(a: &FlyArgs) -> String {
    let mut s = format!("rio fly --missions {} --seed {}", a.missions, a.seed);
    if a.no_faults {
        s.push_str(" --no-faults");
    } else {
        s.push_str(&format!(
            " --drop-rate {} --burst-rate {:.4} --imu-jitter {} --max-delay-ms {} --stall-rate {}",
            a.drop_rate, a.burst_rate, a.imu_jitter, a.max_delay_ms, a.stall_rate
        ));
    }
    if let Some(b) = a.scan_budget_ms {
        s.push_str(&format!(" --scan-budget-ms {b}"));
    }
    if let Some(c) = &a.config {
        s.push_str(&format!(" --config {}", c.display()));
    }
    if a.matched_noise {
        s.push_str(" --matched-noise");
    }
    s
}

pub fn fly_command(args: &FlyArgs) -> CliResult<()> {
    let sim = match &args.config {
        Some(path) => {
            SimConfig::from_toml_file(path).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?
        }
        None => SimConfig::default(),
    };
    let estimator_noise = EstimatorNoise::matched_if(args.matched_noise);
    let mut base = FlyConfig { sim, faults: args.fault_config()?, estimator_noise, ..FlyConfig::default() };
    if let Some(b) = args.scan_budget_ms {
        if !(b.is_finite() && b >= 0.0) {
            return Err(CliError::input(format!("--scan-budget-ms {b}: must be finite and >= 0")));
        }
        base.estimator.online.scan_budget_ms = Some(b);
    }
    base.validate().map_err(CliError::input)?;
    create_dir(&args.out)?;
    let io = |e: std::io::Error| CliError::input(format!("cannot write the output: {e}"));

    let mission_s = rio_fly::Mission::new(&base.sim.mission, &base.landing).map_err(CliError::input)?.deadline();
    let bar = progress::bar("flying ", (mission_s * args.missions as f64).ceil() as u64);
    let (mut rows, mut figures, mut failures) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..args.missions {
        let seed = args.seed.wrapping_add(i);
        let cfg = FlyConfig { seed, ..base.clone() };
        let offset = mission_s * i as f64;
        let flight = fly(&cfg, &mut |t| bar.set_position((offset + t) as u64)).map_err(|e| {
            let message = format!("mission {} (seed {seed}): {e}", i + 1);
            if e.is_bad_input() {
                CliError::input(message)
            } else {
                CliError::internal(message)
            }
        })?;
        let metrics = mission_metrics(&flight).map_err(CliError::internal)?;
        if !metrics.completed {
            failures.push(format!("mission {} (seed {seed}): {}", i + 1, metrics.outcome));
        }
        figures.extend(write_mission(&args.out, &flight, i as usize + 1).map_err(io)?);
        rows.push(metrics);
    }
    bar.finish_and_clear();

    let table = format_table(&rows);
    let command = command_line(args);
    let json = serde_json::json!({ "command": command, "estimator_noise": estimator_noise, "missions": rows });
    let json = serde_json::to_string_pretty(&json).map_err(|e| CliError::internal(format!("{JSON_FILE}: {e}")))?;
    write_file(&args.out.join(JSON_FILE), &format!("{json}\n")).map_err(io)?;
    let noise = format!("estimator noise: {estimator_noise}");
    write_file(&args.out.join(SUMMARY_FILE), &format!("{command}\n{noise}\n\n{table}")).map_err(io)?;
    write_file(&args.out.join(REPORT_FILE), &report_html(&rows, &figures, &command)).map_err(io)?;
    let wall: f64 = rows.iter().map(|r| r.wall_s).sum();
    super::print_stdout(&format!(
        "rio fly: {} missions, the estimator as the only observer ({noise})\n\n{table}\n{:.1} s of flight in {wall:.1} s\noutput: {}\n",
        rows.len(),
        rows.iter().map(|r| r.duration_s).sum::<f64>(),
        args.out.display()
    ));
    if !failures.is_empty() {
        return Err(CliError::internal(format!("not every mission completed: {}", failures.join("; "))));
    }
    Ok(())
}
