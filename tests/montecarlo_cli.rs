//! `rio montecarlo` through the binary: the ablation table, the output files, bad arguments.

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
fn ablations_give_the_four_variants_side_by_side_and_the_files() {
    let dir = temp_dir("ablations");
    let o = rio(&["montecarlo", "--runs", "2", "--config", "short.toml", "--ablations", "--jobs", "2"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}\n{}", String::from_utf8_lossy(&o.stderr));
    let header = text.lines().find(|l| l.starts_with("metric (mean ± std)")).unwrap_or_else(|| panic!("{text}"));
    for v in ["full", "doppler-only", "no-landmarks", "fixed-calibration"] {
        assert!(header.contains(v), "{v} not in {header}");
        assert!(text.contains(&format!("NEES consistency ({v}): M = 2 runs")), "{text}");
    }
    assert!(text.contains("full's gain: drift ratio") && text.contains("full's gain: MAE ratio"), "{text}");
    let out = dir.join("rio-montecarlo");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("montecarlo.json")).unwrap()).unwrap();
    assert_eq!(json["per_run"].as_array().unwrap().len(), 8);
    assert_eq!(json["variants"].as_array().unwrap().len(), 4);
    assert_eq!(json["comparisons"].as_array().unwrap().len(), 3);
    assert_eq!(json["variants"][0]["variant"], "full");
    let csv = std::fs::read_to_string(out.join("montecarlo_nees.csv")).unwrap();
    assert!(csv.lines().skip(1).any(|l| l.starts_with("fixed-calibration,")));
    // The consistency plot: every variant's curve and the bounds, as SVG and PNG.
    let svg = std::fs::read_to_string(out.join("montecarlo_nees.svg")).unwrap();
    for v in ["full (", "doppler-only (", "no-landmarks (", "fixed-calibration (", "95 % bounds for M = 2"] {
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
