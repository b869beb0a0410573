//! The `rio` command-line program.
//!
//! With no arguments it simulates the built-in mission (a drone flying the paper's
//! closed-loop pattern twice in a room, TI AWR1843-like radar, 200 Hz IMU), runs the
//! radar-inertial estimator on it and prints a summary. `rio run`, `rio eval`,
//! reports and plots are the subject of issue 5.

use rio::RioConfig;
use rio_cli::run::{position_errors, run, Start};
use rio_cli::sim::{simulate, SimConfig};
use sensors::{Record, StampedPose};

const HELP: &str = "rio: radar-inertial odometry (Michalczyk et al. 2023) in Rust

USAGE:
    rio [--seed N]

With no arguments: simulate the built-in mission (seed 1), run the estimator on it
and print the summary. The simulator and estimator are documented in docs/.

OPTIONS:
    --seed N    seed of the simulated world and sensor noise (default 1)
    -h, --help  this text";

fn main() {
    std::process::exit(match real_main() {
        Ok(()) => 0,
        Err((code, message)) => {
            eprintln!("rio: {message}");
            code
        }
    });
}

fn real_main() -> Result<(), (i32, String)> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = SimConfig::default();
    let mut i = 0;
    while i < args.len() {
        match args[i].as_str() {
            "-h" | "--help" => {
                println!("{HELP}");
                return Ok(());
            }
            "--seed" => {
                let v = args.get(i + 1).ok_or((2, "--seed needs a value".to_string()))?;
                config.seed = v.parse().map_err(|_| (2, format!("--seed: '{v}' is not a whole number")))?;
                i += 1;
            }
            other => return Err((2, format!("unknown argument '{other}' (see rio --help)"))),
        }
        i += 1;
    }
    let t0 = std::time::Instant::now();
    let sim = simulate(&config).map_err(|e| (2, e.to_string()))?;
    let sim_s = t0.elapsed().as_secs_f64();
    let records = sim.records();
    let truth: Vec<StampedPose> = sim.ground_truth.clone();
    // Biases and tilt from the rest before take-off; position and yaw from the known start.
    let start = Start::Rest { reference: Some(truth[0]) };
    let mut rio_config = RioConfig::default();
    // The simulated radar aliases Dopplers like a configured AWR1843; the estimator is told.
    rio_config.doppler_unwrap.unambiguous_velocity = Some(config.radar.max_unambiguous_velocity_m_s);
    let out = run(&records, &rio_config, &sim.extrinsics, start).map_err(|e| (1, e.to_string()))?;

    let errors = position_errors(&out.estimates, &truth);
    let n = errors.len().max(1) as f64;
    let mae = errors.iter().fold(nalgebra::Vector3::zeros(), |acc, (_, e)| acc + e.abs()) / n;
    let rmse = (errors.iter().map(|(_, e)| e.norm_squared()).sum::<f64>() / n).sqrt();
    let distance: f64 = truth.windows(2).map(|w| (w[1].position - w[0].position).norm()).sum();
    let final_error = errors.last().map(|(_, e)| e.norm()).unwrap_or(f64::NAN);
    let mut scan_ms: Vec<f64> = out.scans.iter().map(|s| s.processing_s * 1e3).collect();
    scan_ms.sort_by(f64::total_cmp);
    let median_scan_ms = scan_ms.get(scan_ms.len() / 2).copied().unwrap_or(0.0);
    let scan_total: f64 = scan_ms.iter().sum::<f64>() / 1e3;
    let imu_us = (out.wall_s - scan_total).max(0.0) / out.imu_steps.max(1) as f64 * 1e6;
    let duration = sim.stats.duration_s;
    let ext_err = (out.final_extrinsics.translation - sim.extrinsics.translation).norm();
    let rot_err = out.final_extrinsics.rotation.angle_to(&sim.extrinsics.rotation).to_degrees();
    let accepted = |f: fn(&rio::ScanReport) -> usize| out.scans.iter().map(f).sum::<usize>();

    println!(
        "rio: simulated mission (seed {}), {:.1} s, {:.2} m flown, {} scans, {} IMU samples",
        config.seed,
        duration,
        distance,
        sim.scans.len(),
        sim.imu.len()
    );
    println!();
    println!("  accuracy");
    println!(
        "    final drift            {:>8.3} m   {:>6.2} % of distance",
        final_error,
        100.0 * final_error / distance
    );
    println!("    norm of MAE (eq. 8)    {:>8.3} m   (x {:.3}, y {:.3}, z {:.3})", mae.norm(), mae.x, mae.y, mae.z);
    println!("    ATE RMSE (no align)    {:>8.3} m", rmse);
    println!("    extrinsics error       {:>8.3} m   {:>6.2} deg", ext_err, rot_err);
    println!("  updates accepted (rejected)");
    println!(
        "    Doppler points         {:>8} ({})",
        accepted(|s| s.doppler.accepted),
        accepted(|s| s.doppler.rejected)
    );
    println!("    trail detections       {:>8} ({})", accepted(|s| s.trail.accepted), accepted(|s| s.trail.rejected));
    println!(
        "    landmark ranges        {:>8} ({})",
        accepted(|s| s.landmark.accepted),
        accepted(|s| s.landmark.rejected)
    );
    println!("    landmarks promoted     {:>8}", accepted(|s| s.promoted));
    println!("  timing (this machine)");
    println!("    simulation             {:>8.2} s", sim_s);
    println!(
        "    estimator              {:>8.2} s   real-time factor {:.0}x",
        out.wall_s,
        duration / out.wall_s.max(1e-9)
    );
    println!("    per radar scan         {:>8.3} ms median", median_scan_ms);
    println!("    per IMU step           {:>8.2} us mean", imu_us);
    if !out.warnings.is_empty() {
        println!("  {} warnings, first: {}", out.warnings.len(), out.warnings[0]);
    }
    let _ = records.iter().filter(|r| matches!(r, Record::GroundTruth(_))).count();
    Ok(())
}
