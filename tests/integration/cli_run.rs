//! The `rio` binary end to end: simulate a short flight, run it from the dataset
//! directory, a ROS 1 bag and an MCAP file, and check the output folder.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RIO: &str = env!("CARGO_BIN_EXE_rio");

/// A short random flight (about 26 s of data with the rest and hover) to keep the test quick.
const SHORT_FLIGHT: &str = "scenario = \"random\"\n[random_flight]\nflight_s = 8\n";

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rio-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rio(args: &[&str], cwd: &Path) -> Output {
    Command::new(RIO).args(args).current_dir(cwd).output().expect("the rio binary runs")
}

fn assert_success(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn check_output_folder(out: &Path) {
    for f in ["trajectory.tum", "states.csv", "calibration.toml", "summary.txt", "groundtruth.tum", "metrics.json"] {
        assert!(out.join(f).is_file(), "{} missing", out.join(f).display());
    }
    let trajectory = sensors::io::read_tum(out.join("trajectory.tum")).unwrap();
    assert!(trajectory.len() > 1000, "{} poses", trajectory.len());
    let states = sensors::io::read_states_csv(out.join("states.csv")).unwrap();
    assert_eq!(states.rows.len(), trajectory.len());
    assert_eq!(states.covariance_names.len(), 15);
    assert!(states.rows.iter().all(|r| r.extrinsics.is_some()));
    sensors::io::read_calibration(out.join("calibration.toml")).unwrap();
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let drift = metrics["final_drift_percent"].as_f64().unwrap();
    assert!(
        drift.is_finite() && metrics["ate_rmse_se3_m"].as_f64().unwrap() <= metrics["ate_rmse_m"].as_f64().unwrap()
    );
    // The estimator's own timing: a median and a tail for each of its two kinds of work.
    for key in ["imu_propagation_us", "radar_scan_ms"] {
        let t = |q: &str| metrics[key][q].as_f64().unwrap_or_else(|| panic!("{key}.{q} missing"));
        assert!(0.0 < t("median") && t("median") <= t("p90") && t("p90") <= t("p99"), "{key}: {}", metrics[key]);
    }
    let truth = sensors::io::read_tum(out.join("groundtruth.tum")).unwrap();
    assert!(!truth.is_empty());
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    assert!(summary.contains("ATE RMSE"), "{summary}");
    assert!(summary.contains("per IMU propagation") && summary.contains("p99"), "{summary}");
    // The radar noise it learnt, beside the configured: the simulated radar's 1.5° and 3°.
    let angular = summary.lines().find(|l| l.trim_start().starts_with("angular noise")).expect("learnt noise");
    let scale: f64 = angular.split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!((scale - 1.0).abs() < 0.1, "{angular}");
    // The calibration's uncertainty beside its error (or, from a dataset's true calibration,
    // its change), and the error within three of it.
    let degrees = |labels: &[&str]| -> f64 {
        let line = summary.lines().find(|l| labels.iter().any(|label| l.trim_start().starts_with(label)));
        line.unwrap_or_else(|| panic!("{labels:?}")).split_whitespace().rev().nth(1).unwrap().parse().unwrap()
    };
    let error = degrees(&["extrinsics error", "extrinsics change"]);
    let sigma = degrees(&["extrinsics σ at the end"]);
    assert!(sigma > 0.0 && error < 3.0 * sigma, "error {error}°, σ {sigma}°\n{summary}");
    check_scans_csv(&out.join("scans.csv"));
}

/// scans.csv: a header, then one row per scan of as many fields, times increasing, the
/// static points never more than the points kept.
fn check_scans_csv(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"));
    let (t, kept, statics) = (col("t"), col("points_kept"), col("static_points"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 10, "{} scans", rows.len());
    let mut last = f64::MIN;
    for r in &rows {
        assert!(r.len() >= header.len() - 1, "{r:?}");
        let now: f64 = r[t].parse().unwrap();
        assert!(now > last, "scan times not increasing at {now}");
        last = now;
        assert!(r[statics].parse::<usize>().unwrap() <= r[kept].parse::<usize>().unwrap(), "{r:?}");
    }
    // Every flight here starts at rest, where no axis of the calibration is excited.
    let held = col("calibration_axes_held");
    assert_eq!(rows[0][held], "3", "the first scan, at rest");
    assert!(rows.iter().all(|r| r[held].parse::<usize>().is_ok_and(|n| n <= 3)));
}

#[test]
fn simulate_then_run_dataset_bag_and_mcap() {
    let dir = temp_dir("run");
    std::fs::write(dir.join("short.toml"), SHORT_FLIGHT).unwrap();
    let o = rio(&["simulate", "--out", "sim", "--config", "short.toml", "--bag", "--mcap"], &dir);
    assert_success(&o);
    for f in ["imu.csv", "radar.csv", "groundtruth.tum", "calibration.toml", "recording.bag", "recording.mcap"] {
        assert!(dir.join("sim").join(f).is_file(), "{f} missing");
    }

    let o = rio(&["run", "sim", "--out", "out_dir"], &dir);
    assert_success(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("output: out_dir"), "{stdout}");
    check_output_folder(&dir.join("out_dir"));

    for (input, out) in [("sim/recording.bag", "out_bag"), ("sim/recording.mcap", "out_mcap")] {
        let o = rio(&["run", input, "--out", out, "--ablation", "doppler-only"], &dir);
        assert_success(&o);
        check_output_folder(&dir.join(out));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_starts_from_ground_truth_with_a_given_calibration() {
    let dir = temp_dir("start");
    std::fs::write(dir.join("short.toml"), SHORT_FLIGHT).unwrap();
    assert_success(&rio(&["simulate", "--out", "sim", "--config", "short.toml", "--seed", "3"], &dir));
    let o =
        rio(&["run", "sim", "--out", "o", "--start", "ground-truth", "--calibration", "sim/calibration.toml"], &dir);
    assert_success(&o);
    check_output_folder(&dir.join("o"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulated_data_runs_on_the_defaults_unless_matched_noise_is_asked_for() {
    let dir = temp_dir("noise");
    std::fs::write(dir.join("short.toml"), SHORT_FLIGHT).unwrap();
    assert_success(&rio(&["simulate", "--out", "sim", "--config", "short.toml"], &dir));
    let defaults = rio(&["run", "sim", "--out", "d"], &dir);
    let matched = rio(&["run", "sim", "--out", "m", "--matched-noise"], &dir);
    assert_success(&defaults);
    assert_success(&matched);
    let line = |o: &Output| {
        let text = String::from_utf8_lossy(&o.stdout).to_string();
        text.lines().find(|l| l.starts_with("estimator noise: ")).unwrap_or_else(|| panic!("{text}")).to_string()
    };
    assert!(line(&defaults).starts_with("estimator noise: defaults (RioConfig::default()"), "{}", line(&defaults));
    assert!(line(&matched).starts_with("estimator noise: matched to the simulator"), "{}", line(&matched));
    let summary = std::fs::read_to_string(dir.join("d").join("summary.txt")).unwrap();
    assert!(summary.contains("estimator noise: defaults"), "{summary}");
    let nees = |out: &str| {
        let text = std::fs::read_to_string(dir.join(out).join("metrics.json")).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()["nees_position_mean"].as_f64().unwrap()
    };
    assert_ne!(nees("d"), nees("m"), "--matched-noise changed nothing");

    // A recording that is not known to be simulated has no noise to match.
    std::fs::remove_file(dir.join("sim").join("sim_config.toml")).unwrap();
    let o = rio(&["run", "sim", "--out", "x", "--matched-noise"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("sim_config.toml"));
    let _ = std::fs::remove_dir_all(&dir);
}
