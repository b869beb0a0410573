//! Where a filter's inconsistency sits: the normalised squared error of every IMU state
//! block, per axis, averaged over seeded simulated runs, in time bins.
//!
//! For a consistent filter each entry `e_k² / P_kk` averages 1 (the diagonal of the NEES).
//! Above 1 the filter is overconfident on that axis, below 1 cautious. Switching noise
//! sources of the simulator off one at a time (`--sim-config`) and comparing tables is how
//! the causes in docs/rio.md, "What made the filter overconfident", were found.
//!
//! ```sh
//! cargo run --release --example nees_by_block -- --runs 30
//! cargo run --release --example nees_by_block -- --runs 30 --sim-config no_angle_noise.toml
//! cargo run --release --example nees_by_block -- --estimator-config mine.toml --signed
//! ```

use clap::Parser;
use rayon::prelude::*;
use rio::{Ablation, RioConfig};
use rio_batch::matched_estimator_config;
use rio_batch::run::{run, Start};
use rio_sim::{simulate, SimConfig};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

#[derive(Parser)]
#[command(about = "Per-axis normalised squared errors of every IMU state block over seeded simulated runs")]
struct Args {
    /// Seeds 1..=N.
    #[arg(long, default_value_t = 20)]
    runs: u64,
    /// Simulator settings (a SimConfig TOML, as `rio simulate --config`). Default: the mission.
    #[arg(long)]
    sim_config: Option<PathBuf>,
    /// Estimator settings used as they are (a RioConfig TOML). Default: the built-in
    /// settings with the simulated sensors' noise, as `rio montecarlo` uses.
    #[arg(long)]
    estimator_config: Option<PathBuf>,
    /// Only the Doppler updates.
    #[arg(long)]
    doppler_only: bool,
    /// Time bin, s.
    #[arg(long, default_value_t = 5.0)]
    bin_s: f64,
    /// Also print the mean signed position and velocity errors and their RMS (a mean far
    /// from zero against the RMS is a bias shared by the runs, not noise).
    #[arg(long)]
    signed: bool,
}

/// The 15 error-state components [δp, δθ, δv, δb_a, δb_g].
const LABELS: [&str; 5] = ["position", "orientation", "velocity", "accel bias", "gyro bias"];

/// One estimate's time bin, its normalised squared errors, and its signed p and v errors.
type Sample = (usize, [f64; 15], [f64; 6]);

fn read<T: serde::de::DeserializeOwned>(path: &PathBuf) -> Result<T, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    toml::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The samples of one seed.
fn one_run(seed: u64, sim: &SimConfig, estimator: Option<&RioConfig>, args: &Args) -> Result<Vec<Sample>, String> {
    let sim_config = SimConfig { seed, ..sim.clone() };
    let sim = simulate(&sim_config).map_err(|e| e.to_string())?;
    let mut config = match estimator {
        Some(c) => c.clone(),
        None => matched_estimator_config(&sim_config, RioConfig::default()),
    };
    if args.doppler_only {
        config = config.ablation(Ablation::DopplerOnly);
    }
    let start = Start::Rest { reference: sim.ground_truth.first().copied() };
    let out = run(&sim.records(), &config, &sim.extrinsics, start).map_err(|e| e.to_string())?;
    let index: std::collections::HashMap<i64, usize> = sim.imu.iter().enumerate().map(|(i, s)| (s.t.0, i)).collect();
    let t0 = sim.imu[0].t;
    Ok(out
        .estimates
        .iter()
        .filter_map(|e| {
            let i = *index.get(&e.t.0)?;
            let (pose, truth) = (&sim.ground_truth[i], &sim.imu_truth[i]);
            let errors = [
                e.state.p - pose.position,
                eskf::so3::log(&(pose.orientation.inverse() * e.state.q)),
                e.state.v - truth.velocity,
                e.state.b_a - truth.accel_bias,
                e.state.b_g - truth.gyro_bias,
            ];
            let normalised = std::array::from_fn(|k| errors[k / 3][k % 3].powi(2) / e.imu_variance[k]);
            let signed = std::array::from_fn(|k| errors[2 * (k / 3)][k % 3]);
            Some(((e.t.seconds_since(t0) / args.bin_s) as usize, normalised, signed))
        })
        .collect())
}

fn main() {
    let args = Args::parse();
    let parsed = (
        args.sim_config.as_ref().map(read::<SimConfig>).transpose(),
        args.estimator_config.as_ref().map(read::<RioConfig>).transpose(),
    );
    let (sim, estimator) = match parsed {
        (Ok(s), Ok(e)) => (s.unwrap_or_default(), e),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("nees_by_block: {e}");
            std::process::exit(2);
        }
    };
    let runs: Vec<Vec<Sample>> = match (1..=args.runs)
        .into_par_iter()
        .map(|seed| one_run(seed, &sim, estimator.as_ref(), &args).map_err(|e| format!("seed {seed}: {e}")))
        .collect::<Result<_, _>>()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("nees_by_block: {e}");
            std::process::exit(1);
        }
    };
    let bins = runs.iter().flatten().map(|s| s.0 + 1).max().unwrap_or(0);
    let (mut sum, mut signed, mut squares, mut count) =
        (vec![[0.0; 15]; bins], vec![[0.0; 6]; bins], vec![[0.0; 6]; bins], vec![0usize; bins]);
    for (bin, normalised, errors) in runs.iter().flatten() {
        count[*bin] += 1;
        for k in 0..15 {
            sum[*bin][k] += normalised[k];
        }
        for k in 0..6 {
            signed[*bin][k] += errors[k];
            squares[*bin][k] += errors[k] * errors[k];
        }
    }
    let mut out = String::new();
    let _ = writeln!(out, "{} runs; e²/P per axis (x y z), 1 if consistent", args.runs);
    let header: Vec<String> = LABELS.iter().map(|l| format!("{l:^19}")).collect();
    let _ = writeln!(out, "  t [s] | {}", header.join("|"));
    for b in (0..bins).filter(|&b| count[b] > 0) {
        let n = count[b] as f64;
        let cells: Vec<String> = (0..5)
            .map(|blk| (0..3).map(|k| format!("{:5.2}", sum[b][3 * blk + k] / n)).collect::<Vec<_>>().join(" "))
            .map(|c| format!(" {c} "))
            .collect();
        let _ = writeln!(out, "{:7.0} | {}", b as f64 * args.bin_s, cells.join("|"));
    }
    if args.signed {
        let _ = writeln!(out, "\nmean signed error and RMS over the runs: position (mm), velocity (mm/s)");
        let _ =
            writeln!(out, "  t [s] |   mean δp x y z    |    RMS δp x y z    |   mean δv x y z    |    RMS δv x y z");
        for b in (0..bins).filter(|&b| count[b] > 0) {
            let n = count[b] as f64;
            let mean = |k: usize| format!("{:6.1}", 1e3 * signed[b][k] / n);
            let rms = |k: usize| format!("{:6.1}", 1e3 * (squares[b][k] / n).sqrt());
            let row = |f: &dyn Fn(usize) -> String, r: std::ops::Range<usize>| r.map(f).collect::<String>();
            let _ = writeln!(
                out,
                "{:7.0} | {} | {} | {} | {}",
                b as f64 * args.bin_s,
                row(&mean, 0..3),
                row(&rms, 0..3),
                row(&mean, 3..6),
                row(&rms, 3..6)
            );
        }
    }
    // One write at the end: a closed pipe (`| head`) ends the output, not the program.
    let _ = std::io::stdout().write_all(out.as_bytes());
}
