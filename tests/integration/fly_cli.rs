//! `rio fly` through the binary: the table, the output folder, bad options.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RIO: &str = env!("CARGO_BIN_EXE_rio");
/// One small lap instead of the default pattern twice: about 8 m in 30 s.
const SHORT_MISSION: &str = "[mission]\nlaps = 1\nloop_size_m = [2.0, 1.6]\nloop_back_m = 0.8\n";

fn rio(args: &[&str], dir: &Path) -> Output {
    Command::new(RIO).args(args).current_dir(dir).output().expect("the rio binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rio-fly-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("short.toml"), SHORT_MISSION).unwrap();
    dir
}

#[test]
fn a_short_mission_prints_the_table_and_writes_the_report() {
    let dir = temp_dir("short");
    let o = rio(&["fly", "--missions", "1", "--seed", "7", "--config", "short.toml", "--out", "out"], &dir);
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{text}\n{}", String::from_utf8_lossy(&o.stderr));
    assert!(text.contains("dist [m]") && text.contains("completed (seed 7)"), "{text}");
    assert!(text.contains("(estimator noise: defaults)"), "{text}");
    let out = dir.join("out");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fly.json")).unwrap()).unwrap();
    let m = &json["missions"][0];
    assert_eq!(m["completed"], true, "{m}");
    let distance = m["distance_m"].as_f64().unwrap();
    assert!((6.5..10.0).contains(&distance), "distance {distance} m");
    assert!(m["mae_norm_m"].as_f64().unwrap() < 0.3, "{m}");
    assert!(m["scans_dropped_random"].as_u64().unwrap() > 0, "{m}");
    assert!(json["command"].as_str().unwrap().starts_with("rio fly --missions 1 --seed 7"));
    assert_eq!(json["estimator_noise"], "defaults");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert_eq!(html.matches("<svg").count(), 3, "three figures inline");
    for f in ["mission1_top_view.svg", "mission1_position.png", "mission1_errors.svg", "summary.txt"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let csv = std::fs::read_to_string(out.join("mission1").join("flight.csv")).unwrap();
    assert!(csv.lines().count() > 30 * 200, "{} rows", csv.lines().count());
    let tum = std::fs::read_to_string(out.join("mission1").join("trajectory.tum")).unwrap();
    let gt = std::fs::read_to_string(out.join("mission1").join("groundtruth.tum")).unwrap();
    assert_eq!(tum.lines().count(), gt.lines().count());
}

#[test]
fn bad_options_exit_with_code_2() {
    let dir = temp_dir("bad");
    for args in [
        &["fly", "--drop-rate", "1.5"][..],
        &["fly", "--missions", "0"],
        &["fly", "--imu-jitter", "0.5"],
        &["fly", "--config", "missing.toml"],
    ] {
        let o = rio(args, &dir);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    }
    let o = rio(&["fly", "--drop-rate", "1.5"], &dir);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.starts_with("rio: ") && err.contains("drop_rate"), "{err}");
    assert!(!dir.join("rio-fly").exists(), "no output folder for bad options");
}
