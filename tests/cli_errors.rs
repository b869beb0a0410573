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
