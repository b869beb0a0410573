//! `rio run` on dataset directories written by another program (shared/data, an
//! independent simulator), as a user runs it: the defaults, the recording's
//! calibration.toml, no ground truth at the start (imu.csv, radar.csv and calibration.toml
//! copied without groundtruth.tum), evaluated afterwards with `rio eval` against the
//! truth the estimator never saw. Skipped where shared/data is not beside the repository.

use std::path::{Path, PathBuf};
use std::process::Command;

fn shared(name: &str) -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data").join(name);
    if dir.is_dir() {
        Some(dir)
    } else {
        eprintln!("skipped: {} not found", dir.display());
        None
    }
}

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rio-third-party-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A copy of the sensor files of `dataset` alone: what a user without ground truth has.
fn without_ground_truth(dataset: &Path, tag: &str) -> PathBuf {
    let dir = scratch(&format!("{tag}-input"));
    // The sensors as a user has them (the barometer where the flight has one), no truth.
    for f in ["imu.csv", "radar.csv", "calibration.toml", "baro.csv"] {
        if f != "baro.csv" || dataset.join(f).exists() {
            std::fs::copy(dataset.join(f), dir.join(f)).unwrap();
        }
    }
    dir
}

fn rio(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let out = Command::new(env!("CARGO_BIN_EXE_rio")).args(args).output().unwrap();
    assert!(out.status.success(), "rio {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

/// Runs `rio run INPUT [--config]` into a fresh folder and returns it.
fn run(input: &Path, config: Option<&str>, tag: &str) -> PathBuf {
    let out = scratch(tag);
    let mut args = vec![std::ffi::OsStr::new("run"), input.as_os_str(), "--out".as_ref(), out.as_os_str()];
    let file = out.join("settings.toml");
    if let Some(text) = config {
        std::fs::write(&file, text).unwrap();
        args.extend([std::ffi::OsStr::new("--config"), file.as_os_str()]);
    }
    rio(&args);
    out
}

/// `rio eval --json` of a run's trajectory against the dataset's ground truth.
fn evaluate(run: &Path, dataset: &Path) -> serde_json::Value {
    let (est, gt) = (run.join("trajectory.tum"), dataset.join("groundtruth.tum"));
    let out = rio(&["eval".as_ref(), est.as_os_str(), gt.as_os_str(), "--json".as_ref()]);
    serde_json::from_slice(&out.stdout).unwrap()
}

fn metric(m: &serde_json::Value, key: &str) -> f64 {
    m[key].as_f64().unwrap_or_else(|| panic!("{key} missing in {m}"))
}

/// A column of a CSV file with a header, as numbers.
fn column(path: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let k = lines.next().unwrap().split(',').position(|c| c == name).unwrap();
    lines.map(|l| l.split(',').nth(k).unwrap().parse().unwrap()).collect()
}

/// Yaw, degrees, of each row of a states.csv.
fn yaw_deg(states: &Path) -> Vec<(f64, f64)> {
    let t = column(states, "t");
    let q: Vec<Vec<f64>> = ["qx", "qy", "qz", "qw"].iter().map(|c| column(states, c)).collect();
    (0..t.len())
        .map(|i| {
            let (x, y, z, w) = (q[0][i], q[1][i], q[2][i], q[3][i]);
            (t[i], (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)).to_degrees())
        })
        .collect()
}

#[test]
fn without_ground_truth_flight_a_is_the_run_that_starts_from_it() {
    let Some(dataset) = shared("flight-a") else { return };
    let with = run(&dataset, None, "a-with");
    let without = run(&without_ground_truth(&dataset, "a"), None, "a-without");
    let (m_with, m_without) = (evaluate(&with, &dataset), evaluate(&without, &dataset));
    let (d_with, d_without) = (metric(&m_with, "final_drift_percent"), metric(&m_without, "final_drift_percent"));
    eprintln!("flight-a final drift: {d_without:.3} % without ground truth, {d_with:.3} % from it");
    // The start defines the world frame either way; flight-a starts at the origin with
    // identity orientation, so both runs are one (measured: identical, 0.46 %).
    assert!((d_with - d_without).abs() < 0.1, "{d_without} % vs {d_with} %");
    assert!(d_without < 1.0, "{d_without} %");
    // The flight rests for its first 3 s: the yaw moves only as the gyroscope says.
    let rest: Vec<f64> = yaw_deg(&without.join("states.csv"))
        .into_iter()
        .filter(|(t, _)| *t < 1_700_000_003.0)
        .map(|(_, y)| y)
        .collect();
    let spread = rest.iter().cloned().fold(f64::MIN, f64::max) - rest.iter().cloned().fold(f64::MAX, f64::min);
    eprintln!("yaw over the rest: {spread:.3} deg over {} states", rest.len());
    assert!(!rest.is_empty() && spread < 0.2, "yaw moved {spread} deg at rest");
}

#[test]
fn the_defaults_track_the_noise_free_flight_as_they_track_a_noisy_one() {
    let Some(dataset) = shared("flight-a-noiseless") else { return };
    // The defaults assume an AWR1843's 1.5° and 3° of angular noise; the radar noise
    // learnt from the Doppler residuals says there is none, so nothing is
    // over-corrected (measured 0.012 % and 0.001 m; 2.6 % and 0.145 m before).
    let defaults = run(&without_ground_truth(&dataset, "clean"), None, "clean");
    let m = evaluate(&defaults, &dataset);
    let (drift, ate) = (metric(&m, "final_drift_percent"), metric(&m, "ate_rmse_se3_m"));
    eprintln!("noise-free flight, defaults: {drift:.4} %, SE(3) ATE {ate:.4} m");
    assert!(drift < 0.1 && ate < 0.02, "defaults: drift {drift} %, SE(3) ATE {ate} m");
    // Consistency reference, the estimator told the truth (exact directions, a little
    // Doppler noise for the clutter the recording still has): measured 0.01 %, 2 mm.
    let exact = "[radar]\nazimuth_sigma_deg = 0.0\nelevation_sigma_deg = 0.0\ndoppler_sigma = 0.005\n";
    let told = evaluate(&run(&dataset, Some(exact), "clean-told"), &dataset);
    assert!(metric(&told, "final_drift_percent") < 0.1 && metric(&told, "mae_norm_m") < 0.01, "{told}");
}

#[test]
fn an_unknown_noisier_radar_with_its_calibration_far_off_is_tracked_on_the_defaults() {
    let Some(dataset) = shared("flight-b") else { return };
    // flight-b: noise not given (about twice the defaults' angular noise), 10 Hz, faster,
    // the calibration off by up to 25 cm and 15°, with its barometer. Measured on the
    // defaults: 0.33 % final drift, SE(3) ATE 0.088 m, calibration 6.9 cm and 1.51° off
    // after two runs again from the calibration the run before learnt (the first alone:
    // 0.36 %, 0.15 m, 2.7 cm and 4.7°), 3.1 % of the Doppler points rejected (48 % before the
    // noise was learnt from the data).
    let out = run(&without_ground_truth(&dataset, "b"), None, "b");
    let m = evaluate(&out, &dataset);
    let (drift, ate) = (metric(&m, "final_drift_percent"), metric(&m, "ate_rmse_se3_m"));
    let summary = std::fs::read_to_string(out.join("summary.txt")).unwrap();
    assert!(summary.contains("ran again from what it learnt"), "{summary}");
    let learnt = sensors::io::read_calibration(out.join("calibration.toml")).unwrap();
    let truth = sensors::io::read_calibration(dataset.join("calibration_true.toml")).unwrap();
    let rotation_deg = learnt.rotation.angle_to(&truth.rotation).to_degrees();
    eprintln!("flight-b, defaults: SE(3) ATE {ate:.3} m, calibration rotation {rotation_deg:.2} deg off");
    assert!(ate < 0.12 && rotation_deg < 2.0, "SE(3) ATE {ate} m, calibration {rotation_deg} deg off");
    let scans = out.join("scans.csv");
    let accepted: f64 = column(&scans, "doppler_accepted").iter().sum();
    let rejected: f64 = column(&scans, "doppler_rejected").iter().sum();
    let share = rejected / (accepted + rejected);
    eprintln!("flight-b, defaults: {drift:.3} %, {:.1} % of Doppler points rejected", 100.0 * share);
    assert!(drift < 1.0, "{drift} %");
    assert!(share < 0.05, "{:.1} % rejected", 100.0 * share);
}
