//! Our APE and RPE against evo's on two checked-in TUM pairs (eval/tests/data/; the reference
//! values were computed once with evo, see reference.toml for the version and command lines).

use rio_eval::{evaluate, EvalOptions};
use std::path::PathBuf;

fn data(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn close(ours: f64, evo: f64, what: &str) {
    let rel = (ours - evo).abs() / evo.abs();
    println!("{what}: ours {ours}, evo {evo}, relative difference {rel:.1e}");
    assert!(rel < 1e-6, "{what}: ours {ours}, evo {evo}, relative difference {rel:e}");
}

fn check_pair(pair: &str) {
    let text = std::fs::read_to_string(data("reference.toml")).expect("reference.toml");
    let table: toml::Table = text.parse().expect("reference.toml parses");
    let reference = table[pair].as_table().expect("pair table");
    let value = |key: &str| reference[key].as_float().expect(key);

    let truth = sensors::io::read_tum(data(&format!("{pair}_gt.tum"))).expect("truth");
    let estimate = sensors::io::read_tum(data(&format!("{pair}_est.tum"))).expect("estimate");
    let m = evaluate(&estimate, &truth, &EvalOptions::default()).expect("evaluation");

    close(m.ate_rmse_m, value("ape_rmse"), "APE RMSE, no alignment");
    close(m.ate_rmse_se3_m, value("ape_se3_rmse"), "APE RMSE, SE(3) alignment");
    for d in [1, 2, 5] {
        let r = m.rpe.iter().find(|r| r.delta_m == d as f64).expect("RPE segment length");
        close(r.translation_rmse_m, value(&format!("rpe_{d}_trans_rmse")), "RPE translation");
        close(r.rotation_rmse_deg, value(&format!("rpe_{d}_rot_rmse_deg")), "RPE rotation");
    }
}

#[test]
fn pair_a_matches_evo() {
    check_pair("pair_a");
}

#[test]
fn pair_b_epoch_times_late_start_early_end_matches_evo() {
    check_pair("pair_b");
}
