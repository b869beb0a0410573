//! `rio montecarlo` through the binary: the ablation table, the output files, the noise
//! sweep, the calibration offset, the matched-noise reference, bad arguments.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RIO: &str = env!("CARGO_BIN_EXE_rio");
const SHORT_FLIGHT: &str = "scenario = \"random\"\n[random_flight]\nflight_s = 6\n";

fn rio(args: &[&str], dir: &Path) -> Output {
    Command::new(RIO).args(args).current_dir(dir).output().expect("the rio binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rio-mc-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("short.toml"), SHORT_FLIGHT).unwrap();
    dir
}

#[test]
fn ablations_give_the_five_variants_side_by_side_and_the_files() {
    let dir = temp_dir("ablations");
    let o = rio(&["montecarlo", "--runs", "2", "--config", "short.toml", "--ablations", "--jobs", "2"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}\n{}", String::from_utf8_lossy(&o.stderr));
    let header = text.lines().find(|l| l.starts_with("metric (mean ± std)")).unwrap_or_else(|| panic!("{text}"));
    for v in ["full", "doppler-only", "no-landmarks", "fixed-calibration", "no-barometer"] {
        assert!(header.contains(v), "{v} not in {header}");
        assert!(text.contains(&format!("NEES consistency ({v}): M = 2 runs")), "{text}");
    }
    assert!(text.contains("full's gain: drift ratio") && text.contains("full's gain: MAE ratio"), "{text}");
    let out = dir.join("rio-montecarlo");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("montecarlo.json")).unwrap()).unwrap();
    assert_eq!(json["per_run"].as_array().unwrap().len(), 10);
    assert_eq!(json["variants"].as_array().unwrap().len(), 5);
    assert_eq!(json["comparisons"].as_array().unwrap().len(), 4);
    assert_eq!(json["variants"][0]["variant"], "full");
    assert_eq!(json["estimator_noise"], "defaults");
    assert!(text.contains("estimator noise: defaults"), "{text}");
    assert!(!text.contains("sensor noise sweep") && !out.join("montecarlo_noise_scale.svg").exists());
    let csv = std::fs::read_to_string(out.join("montecarlo_nees.csv")).unwrap();
    assert!(csv.starts_with("variant,time_s,average_nees,lower,upper,noise_scale\n"));
    assert!(csv.lines().skip(1).any(|l| l.starts_with("fixed-calibration,") && l.ends_with(",1")));
    // The consistency plot: every variant's curve and the bounds, as SVG and PNG.
    let svg = std::fs::read_to_string(out.join("montecarlo_nees.svg")).unwrap();
    for v in
        ["full (", "doppler-only (", "no-landmarks (", "fixed-calibration (", "no-barometer (", "95 % bounds for M = 2"]
    {
        assert!(svg.contains(v), "{v} not in the plot");
    }
    let png = std::fs::read(out.join("montecarlo_nees.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 5000, "{} bytes", png.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_estimator_config_reaches_every_run() {
    let dir = temp_dir("estimator");
    std::fs::write(dir.join("rio.toml"), "[updates]\ndoppler_model = \"per-point\"\n").unwrap();
    let args = ["montecarlo", "--runs", "1", "--config", "short.toml", "--out"];
    let default = rio(&[&args[..], &["a"]].concat(), &dir);
    let per_point = rio(&[&args[..], &["b", "--estimator-config", "rio.toml"]].concat(), &dir);
    assert_eq!(default.status.code(), Some(0), "{}", String::from_utf8_lossy(&default.stderr));
    assert_eq!(per_point.status.code(), Some(0), "{}", String::from_utf8_lossy(&per_point.stderr));
    let drift = |o: &str| {
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join(o).join("montecarlo.json")).unwrap()).unwrap();
        json["per_run"][0]["metrics"]["final_drift_percent"].as_f64().unwrap()
    };
    assert_ne!(drift("a"), drift("b"), "the estimator config changed nothing");
    std::fs::write(dir.join("typo.toml"), "[updates]\ndoppler_modle = 1\n").unwrap();
    let o = rio(&["montecarlo", "--runs", "1", "--estimator-config", "typo.toml"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", String::from_utf8_lossy(&o.stderr));
    let _ = std::fs::remove_dir_all(&dir);
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_noise_sweep_gives_a_row_per_scale_and_the_plot() {
    let dir = temp_dir("sweep");
    let o =
        rio(&["montecarlo", "--runs", "2", "--config", "short.toml", "--noise-scale", "0.5,2", "--jobs", "2"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("sensor noise: the simulator's times 0.5, 2"), "{text}");
    let rows: Vec<&str> = text.lines().filter(|l| l.contains("  full ") && l.contains(" ± ")).collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert!(rows[0].trim_start().starts_with("0.5  full") && rows[1].trim_start().starts_with("2  full"), "{text}");
    assert!(text.contains("NEES consistency (full, noise ×2): M = 2 runs"), "{text}");

    let out = dir.join("rio-montecarlo");
    let j = json(&out.join("montecarlo.json"));
    assert_eq!(j["noise_scales"], serde_json::json!([0.5, 2.0]));
    assert_eq!(j["estimator_noise"], "defaults");
    let sweep = j["noise_sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 2);
    for (row, scale) in sweep.iter().zip([0.5, 2.0]) {
        assert_eq!(row["noise_scale"], scale);
        assert_eq!((row["ok_runs"].as_u64(), row["failed_runs"].as_u64()), (Some(2), Some(0)), "{row}");
        for key in ["final_drift_percent", "mae_norm_m", "calibration_translation_cm", "calibration_rotation_deg"] {
            assert!(row[key]["mean"].as_f64().unwrap().is_finite() && row[key]["std"].is_f64(), "{key}: {row}");
        }
        let nees = row["average_position_nees"].as_f64().unwrap();
        let inside = row["nees_steps_in_bounds"].as_f64().unwrap();
        assert!(nees > 0.0 && (0.0..=1.0).contains(&inside), "{row}");
    }
    // The same seed at the two scales saw different sensors.
    let per_run = j["per_run"].as_array().unwrap();
    assert_eq!(per_run.len(), 4);
    let mae = |scale: f64| {
        per_run.iter().find(|r| r["seed"] == 1 && r["noise_scale"] == scale).unwrap()["metrics"]["mae_norm_m"]
            .as_f64()
            .unwrap()
    };
    assert_ne!(mae(0.5), mae(2.0));
    let csv = std::fs::read_to_string(out.join("montecarlo_nees.csv")).unwrap();
    assert!(csv.lines().any(|l| l.ends_with(",0.5")) && csv.lines().any(|l| l.ends_with(",2")));

    let svg = std::fs::read_to_string(out.join("montecarlo_noise_scale.svg")).unwrap();
    for label in ["final drift [%]", "norm of MAE [m]", "average position NEES", "95 % bounds for M = 2", "calibration"]
    {
        assert!(svg.contains(label), "{label} not in the sweep plot");
    }
    let png = std::fs::read(out.join("montecarlo_noise_scale.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 5000, "{} bytes", png.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_calibration_offset_starts_every_run_off_the_truth() {
    // With the calibration held fixed the final error is the offset itself.
    let dir = temp_dir("offset");
    std::fs::write(dir.join("fixed.toml"), "[calibration]\nestimate = false\n").unwrap();
    let args = ["montecarlo", "--runs", "1", "--config", "short.toml", "--calibration-offset", "0.2,10"];
    let o = rio(&[&args[..], &["--estimator-config", "fixed.toml"]].concat(), &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}\n{}", String::from_utf8_lossy(&o.stderr));
    let line = "initial calibration: 0.2 m and 10 deg per axis off the truth, the prior loosened to match";
    assert!(text.contains(line), "{text}");
    assert!(text.contains("estimator settings: fixed.toml"), "{text}");
    let j = json(&dir.join("rio-montecarlo").join("montecarlo.json"));
    let offset = serde_json::json!({ "translation_m": 0.2, "rotation_deg": 10.0, "prior_loosened": true });
    assert_eq!(j["calibration_offset"], offset);
    let m = &j["per_run"][0]["metrics"];
    let t = m["calibration_translation_error_m"].as_f64().unwrap();
    assert!((t - 0.2 * 3f64.sqrt()).abs() < 1e-9, "translation error {t} m");
    let off = 10f64.to_radians();
    let angle = nalgebra::UnitQuaternion::from_euler_angles(off, off, off).angle().to_degrees();
    let r = m["calibration_rotation_error_deg"].as_f64().unwrap();
    assert!((r - angle).abs() < 1e-6, "rotation error {r} deg, offset {angle} deg");
    // The prior kept as configured, as for a user who does not know the offset.
    let kept = rio(&[&args[..], &["--configured-calibration-prior", "--out", "kept"]].concat(), &dir);
    let text = String::from_utf8_lossy(&kept.stdout);
    assert_eq!(
        kept.status.code(),
        Some(0),
        "{text}
{}",
        String::from_utf8_lossy(&kept.stderr)
    );
    assert!(text.contains("per axis off the truth, the prior as configured"), "{text}");
    assert_eq!(json(&dir.join("kept/montecarlo.json"))["calibration_offset"]["prior_loosened"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn matched_noise_is_the_labelled_reference() {
    let dir = temp_dir("matched");
    let args = ["montecarlo", "--runs", "1", "--config", "short.toml", "--out"];
    let matched = rio(&[&args[..], &["m", "--matched-noise"]].concat(), &dir);
    let defaults = rio(&[&args[..], &["d"]].concat(), &dir);
    let text = String::from_utf8_lossy(&matched.stdout);
    assert_eq!(matched.status.code(), Some(0), "{text}\n{}", String::from_utf8_lossy(&matched.stderr));
    assert_eq!(defaults.status.code(), Some(0), "{}", String::from_utf8_lossy(&defaults.stderr));
    assert!(text.contains("estimator noise: matched to the simulator"), "{text}");
    let (m, d) = (json(&dir.join("m/montecarlo.json")), json(&dir.join("d/montecarlo.json")));
    assert_eq!(m["estimator_noise"], "matched to the simulator");
    assert_eq!(d["estimator_noise"], "defaults");
    let nees = |j: &serde_json::Value| j["per_run"][0]["metrics"]["nees_position_mean"].as_f64().unwrap();
    assert_ne!(nees(&m), nees(&d), "the noise model changed nothing");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_says_what_the_estimator_is_told() {
    let o = rio(&["montecarlo", "--help"], Path::new("."));
    let help = String::from_utf8_lossy(&o.stdout);
    for s in ["--matched-noise", "--noise-scale", "--calibration-offset", "runs on its defaults"] {
        assert!(help.contains(s), "{s} not in\n{help}");
    }
}

#[test]
fn bad_arguments_exit_2() {
    let dir = temp_dir("bad");
    for args in [
        &["montecarlo", "--runs", "0"][..],
        &["montecarlo", "--runs", "many"],
        &["montecarlo", "--jobs", "0"],
        &["montecarlo", "--scenario", "moon"],
        &["montecarlo", "--frobnicate"],
        &["montecarlo", "--config", "/nonexistent/rio-mc/sim.toml"],
        &["montecarlo", "--noise-scale", "0"],
        &["montecarlo", "--noise-scale", "1,-2"],
        &["montecarlo", "--noise-scale", "1,x"],
        &["montecarlo", "--noise-scale", "1,2,1"],
        &["montecarlo", "--calibration-offset", "0.4"],
        &["montecarlo", "--calibration-offset", "a,b"],
        &["montecarlo", "--calibration-offset", "0.1,95"],
        &["montecarlo", "--configured-calibration-prior"],
    ] {
        let o = rio(args, &dir);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
    std::fs::write(dir.join("bad.toml"), "scenario = \"random\"\nnot_a_key = 1\n").unwrap();
    let o = rio(&["montecarlo", "--config", "bad.toml"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bad.toml"));
    let _ = std::fs::remove_dir_all(&dir);
}
