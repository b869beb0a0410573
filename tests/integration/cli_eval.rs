//! `rio eval EST GT [--json]`: the stable interface scripts rely on, checked against the
//! evo reference values in eval/tests/data/reference.toml.

use std::path::PathBuf;
use std::process::Command;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("eval/tests/data").join(name)
}

#[test]
fn eval_json_matches_evo_ape() {
    let reference: toml::Table = toml::from_str(&std::fs::read_to_string(data("reference.toml")).unwrap()).unwrap();
    for pair in ["pair_a", "pair_b"] {
        let out = Command::new(env!("CARGO_BIN_EXE_rio"))
            .args(["eval", "--json"])
            .arg(data(&format!("{pair}_est.tum")))
            .arg(data(&format!("{pair}_gt.tum")))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        for key in [
            "distance_m",
            "mae_norm_m",
            "final_drift_percent",
            "ate_rmse_m",
            "ate_rmse_se3_m",
            "nees_position_mean",
            "nees_position_in_95",
            "imu_propagation_us",
            "radar_scan_ms",
            "realtime_factor",
        ] {
            assert!(json.get(key).is_some(), "{pair}: key {key} missing");
        }
        let expect = |k: &str| reference[pair][k].as_float().unwrap();
        let got = |k: &str| json[k].as_f64().unwrap();
        assert!((got("ate_rmse_m") - expect("ape_rmse")).abs() < 1e-6 * expect("ape_rmse"));
        assert!((got("ate_rmse_se3_m") - expect("ape_se3_rmse")).abs() < 1e-6 * expect("ape_se3_rmse"));
    }
}

#[test]
fn eval_bad_input_is_exit_2_with_one_line() {
    let out = Command::new(env!("CARGO_BIN_EXE_rio"))
        .args(["eval", "no-such.tum"])
        .arg(data("pair_a_gt.tum"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no-such.tum") && err.trim().lines().count() == 1, "{err}");
}
