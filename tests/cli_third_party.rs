//! `rio run` on a dataset directory written by another program (shared/data, an
//! independent simulator): start from rest, the recording's calibration.toml, with the
//! default settings and with the radar noise the recording really has.

use std::path::{Path, PathBuf};
use std::process::Command;

fn run(input: &Path, config: Option<&str>) -> (f64, f64) {
    let out = std::env::temp_dir().join(format!("rio-third-party-{}-{}", std::process::id(), config.is_some()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rio"));
    cmd.arg("run").arg(input).arg("--out").arg(&out);
    if let Some(text) = config {
        std::fs::create_dir_all(&out).unwrap();
        let file = out.join("exact-radar.toml");
        std::fs::write(&file, text).unwrap();
        cmd.arg("--config").arg(&file);
    }
    let status = cmd.output().unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    (metrics["final_drift_percent"].as_f64().unwrap(), metrics["mae_norm_m"].as_f64().unwrap())
}

#[test]
fn rio_run_tracks_the_third_party_noise_free_flight() {
    let input = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/flight-a-noiseless");
    if !input.is_dir() {
        eprintln!("skipped: {} not found", input.display());
        return;
    }
    // Told the truth (exact directions; a little Doppler noise for the clutter the
    // recording still has), the estimator tracks it almost exactly. Measured: 0.01 %, 2 mm.
    let exact = "[radar]\nazimuth_sigma_deg = 0.0\nelevation_sigma_deg = 0.0\ndoppler_sigma = 0.005\n";
    let (drift, mae) = run(&input, Some(exact));
    assert!(drift < 0.1 && mae < 0.01, "exact radar: drift {drift} %, norm of MAE {mae} m");
    // With the defaults, which assume an AWR1843's 1.5° and 3° of angular noise, the
    // Doppler update expects an attenuation that exact directions do not have: measured
    // 0.99 % and 0.137 m, the price of a noise model that is wrong by that much.
    let (drift, mae) = run(&input, None);
    assert!(drift < 2.0 && mae < 0.25, "defaults: drift {drift} %, norm of MAE {mae} m");
}
