//! Exit codes and messages of the `rio` binary on bad input and usage.

use std::process::{Command, Output};

const RIO: &str = env!("CARGO_BIN_EXE_rio");

fn rio(args: &[&str]) -> Output {
    Command::new(RIO).args(args).current_dir(std::env::temp_dir()).output().expect("the rio binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_exits_zero_and_names_the_commands() {
    let o = rio(&["--help"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8_lossy(&o.stdout);
    for word in ["run", "simulate", "Examples"] {
        assert!(text.contains(word), "{word} not in:\n{text}");
    }
    for sub in ["run", "simulate"] {
        let o = rio(&[sub, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{sub} --help");
    }
}

#[test]
fn a_missing_input_is_exit_2_with_one_line_naming_it() {
    let path = "/nonexistent/rio-cli-test/flight.bag";
    let o = rio(&["run", path, "--out", "/nonexistent/out"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.starts_with("rio: ") && e.contains(path), "{e}");
}

#[test]
fn an_unreadable_file_is_exit_2() {
    let dir = std::env::temp_dir().join(format!("rio-cli-{}-bad", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bag = dir.join("broken.bag");
    std::fs::write(&bag, b"not a bag at all").unwrap();
    let o = rio(&["run", bag.to_str().unwrap(), "--out", dir.join("o").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("broken.bag"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unknown_ablation_is_exit_2() {
    let o = rio(&["run", "--ablation", "no-such-thing"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no-such-thing"));
}

#[test]
fn simulate_needs_out() {
    let o = rio(&["simulate"]);
    assert_eq!(o.status.code(), Some(2));
}

/// A recording the filter cannot start on (its IMU never rests) is the user's to fix: exit 2,
/// with the rest detector's reason and the way out.
#[test]
fn a_recording_without_rest_is_exit_2() {
    let dir = std::env::temp_dir().join(format!("rio-no-rest-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut imu = String::from("t,ax,ay,az,wx,wy,wz\n");
    for k in 0..800 {
        let t = 1.0 + k as f64 * 0.005;
        // Shaken hard and turning all along: no second of it is still.
        imu.push_str(&format!("{t:.3},{:.3},0.0,9.81,0.0,0.0,{:.3}\n", 3.0 * (7.0 * t).sin(), 1.0 + (3.0 * t).cos()));
    }
    std::fs::write(dir.join("imu.csv"), imu).unwrap();
    std::fs::write(dir.join("radar.csv"), "t,x,y,z,doppler\n2.0,3.0,0.5,0.2,-0.1\n").unwrap();
    let calibration = "[radar_in_imu]\ntranslation = [0.0, 0.0, 0.0]\nrotation_xyzw = [0.0, 0.0, 0.0, 1.0]\n";
    std::fs::write(dir.join("calibration.toml"), calibration).unwrap();
    let o = rio(&["run", dir.to_str().unwrap(), "--out", dir.join("out").to_str().unwrap()]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot start the filter") && err.contains("--start ground-truth"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
