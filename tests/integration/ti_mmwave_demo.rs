//! The real TI recording (shared/data/ti-mmwave-demo: IWR6843AOP radar, ADIS16448 IMU and
//! a barometer, hand-carried, no ground truth) as a user runs it: `rio run` on the bag
//! with the calibration.toml beside it, the defaults. Checked without ground truth: the
//! height against the barometer's (2 s averages), no jump while the sensor rests before
//! it is picked up and after it is put down, and the radar's Doppler and distance updates
//! kept while it moves. Skipped where shared/data is not beside the repository.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bag() -> Option<PathBuf> {
    let bag = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ti-mmwave-demo/ti_mmwave_rospkg_demo.bag");
    if bag.is_file() {
        return Some(bag);
    }
    eprintln!("skipped: {} not found", bag.display());
    None
}

/// `rio run bag` with `extra` arguments; the output folder and the summary.
fn run_with(bag: &Path, name: &str, extra: &[&str]) -> (PathBuf, String) {
    let out = std::env::temp_dir().join(format!("rio-ti-demo-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let status = Command::new(env!("CARGO_BIN_EXE_rio"))
        .arg("run")
        .arg(bag)
        .args(extra)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    (out, String::from_utf8_lossy(&status.stdout).into_owned())
}

fn run(bag: &Path) -> PathBuf {
    run_with(bag, "defaults", &[]).0
}

/// The columns `names` of a CSV file with a header, as numbers (empty cells NaN).
fn columns(path: &Path, names: &[&str]) -> Vec<Vec<f64>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let idx: Vec<usize> = names.iter().map(|n| header.iter().position(|h| h == n).unwrap()).collect();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    idx.iter().map(|&k| rows.iter().map(|r| r[k].parse().unwrap_or(f64::NAN)).collect()).collect()
}

/// Means of `x` over consecutive 2 s windows from `t0`.
fn two_second_means(t: &[f64], x: &[f64], t0: f64, windows: usize) -> Vec<f64> {
    (0..windows)
        .map(|w| {
            let a = t0 + 2.0 * w as f64;
            let inside: Vec<f64> =
                t.iter().zip(x).filter(|(t, x)| **t >= a && **t < a + 2.0 && x.is_finite()).map(|(_, x)| *x).collect();
            inside.iter().sum::<f64>() / inside.len().max(1) as f64
        })
        .collect()
}

/// The largest difference between the height of the run in `states` and the barometer's
/// (barometer.csv of the run in `barometer`), as 2 s means relative to their first, m.
fn worst_off_the_barometer(states: &Path, barometer: &Path) -> f64 {
    let s = columns(&states.join("states.csv"), &["t", "pz"]);
    let b = columns(&barometer.join("barometer.csv"), &["t", "height_m"]);
    let (t, pz) = (&s[0], &s[1]);
    let windows = ((t[t.len() - 1] - t[0]) / 2.0) as usize;
    let est = two_second_means(t, pz, t[0], windows);
    let baro = two_second_means(&b[0], &b[1], t[0], windows);
    est.iter().zip(&baro).map(|(e, h)| ((e - est[0]) - (h - baro[0])).abs()).fold(0.0, f64::max)
}

#[test]
fn the_real_recording_keeps_its_height_rests_still_and_keeps_its_dopplers() {
    let Some(bag) = bag() else { return };
    let out = run(&bag);
    let s = columns(&out.join("states.csv"), &["t", "px", "py", "pz", "vx", "vy"]);
    let t = &s[0];
    // Height: within 0.5 m of the barometer's, both taken relative to their first window.
    let worst = worst_off_the_barometer(&out, &out);
    eprintln!("height: worst 2 s mean off the barometer's {worst:.2} m");
    assert!(worst <= 0.5, "{worst} m off the barometer");
    // At rest before it is picked up (the first 11 s) and after it is put down (the last
    // 5 s): no step over 5 cm between scans.
    let scans = columns(
        &out.join("scans.csv"),
        &["t", "ransac_inliers", "doppler_accepted", "trail_accepted", "landmark_accepted"],
    );
    let at = |col: &Vec<f64>, x: f64| col[t.partition_point(|ti| *ti < x).min(t.len() - 1)];
    let pos = |x: f64| nalgebra::Vector3::new(at(&s[1], x), at(&s[2], x), at(&s[3], x));
    let end = scans[0][scans[0].len() - 1];
    for (name, rest) in [("first 11 s", t[0]..t[0] + 11.0), ("last 5 s", end - 5.0..end + 1.0)] {
        let times: Vec<f64> = scans[0].iter().copied().filter(|x| rest.contains(x)).collect();
        let step = times.windows(2).map(|w| (pos(w[1]) - pos(w[0])).norm()).fold(0.0, f64::max);
        eprintln!("rest: largest step between scans in the {name} {:.1} cm", step * 100.0);
        assert!(times.len() > 40 && step <= 0.05, "{step} m step at rest in the {name}");
    }
    // Moving (over 0.2 m/s) with 6 or more RANSAC inliers: at least 90 % give a Doppler update.
    let moving: Vec<usize> = (0..scans[0].len())
        .filter(|&k| scans[1][k] >= 6.0 && at(&s[4], scans[0][k]).hypot(at(&s[5], scans[0][k])) > 0.2)
        .collect();
    let share = moving.iter().filter(|&&k| scans[2][k] > 0.0).count() as f64 / moving.len() as f64;
    eprintln!("moving scans with a Doppler update: {:.1} % of {}", share * 100.0, moving.len());
    assert!(moving.len() > 100 && share >= 0.9, "{share} of {} moving scans", moving.len());
    // And at least half of them a trail or landmark update: this radar reports several
    // points per object, which the association merges (rio::matching::merge).
    let distance = moving.iter().filter(|&&k| scans[3][k] + scans[4][k] > 0.0).count() as f64 / moving.len() as f64;
    eprintln!("moving scans with a trail or landmark update: {:.1} %", distance * 100.0);
    assert!(distance >= 0.5, "{distance} of {} moving scans with a distance update", moving.len());
    let _ = std::fs::remove_dir_all(&out);
}

/// Without the barometer the height rests on the radar and the IMU: its 2 s means within
/// 0.35 m of the barometer's (which the run with it writes) throughout (0.26 m measured;
/// 0.41 m with the elevation gate held at the AWR1843's ±25°, docs/rio.md "A radar wider
/// than the gate"). The scans are timed by the trigger that starts their frame, so the
/// estimator estimates where in the frame they were measured (`[time_offset]
/// estimate_when_trigger_timed`): about the middle of its 18.5 ms, and the summary says so.
/// Timed at the trigger itself, the height sank to −0.82 m.
#[test]
fn without_the_barometer_the_height_holds_and_the_frame_offset_is_estimated() {
    let Some(bag) = bag() else { return };
    let (out, summary) = run_with(&bag, "no-baro", &["--ablation", "no-barometer"]);
    let (reference, _) = run_with(&bag, "baro-reference", &[]);
    let worst = worst_off_the_barometer(&out, &reference);
    eprintln!("without the barometer: worst 2 s mean off the barometer's {worst:.2} m");
    assert!(worst <= 0.35, "{worst} m off the barometer");
    let line = summary.lines().find(|l| l.contains("radar time offset")).expect("the summary reports the offset");
    let offset: f64 = line.split_whitespace().nth(3).unwrap().parse().unwrap();
    eprintln!("{}", line.trim());
    assert!((5.0..=18.5).contains(&offset), "{offset} ms: within the 18.5 ms frame, about its middle");
    assert!(line.contains("timed by a trigger"), "{line}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&reference);
}
