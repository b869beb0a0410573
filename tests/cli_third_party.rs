//! `rio run` on a dataset directory written by another program (shared/data, an
//! independent simulator): defaults, start from rest, the recording's calibration.toml.

use std::path::PathBuf;
use std::process::Command;

#[test]
fn rio_run_tracks_the_third_party_noise_free_flight() {
    let input = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/flight-a-noiseless");
    if !input.is_dir() {
        eprintln!("skipped: {} not found", input.display());
        return;
    }
    let out = std::env::temp_dir().join(format!("rio-third-party-{}", std::process::id()));
    let status =
        Command::new(env!("CARGO_BIN_EXE_rio")).arg("run").arg(&input).arg("--out").arg(&out).output().unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let drift = metrics["final_drift_percent"].as_f64().unwrap();
    let mae = metrics["mae_norm_m"].as_f64().unwrap();
    // Measured: 0.06 % and 0.012 m (docs/rio.md).
    assert!(drift < 0.5 && mae < 0.05, "drift {drift} %, norm of MAE {mae} m");
    let _ = std::fs::remove_dir_all(&out);
}
