//! The `rio` command-line program (docs/cli.md).
//!
//! - `rio`: simulate the built-in mission, run the estimator, print the summary and write
//!   the output folder (rio-output/).
//! - `rio run [INPUT]`: the same on a dataset directory, a ROS 1 bag or an MCAP file.
//! - `rio simulate --out DIR`: write a simulated dataset (optionally a bag and an MCAP).
//!
//! Exit codes: 0 success, 2 bad input or usage, 1 internal failure.

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    // An internal failure is one line on stderr and exit code 1, not a panic trace.
    std::panic::set_hook(Box::new(|info| {
        let what = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "panic".to_string());
        let at = info.location().map(|l| format!(" at {}:{}", l.file(), l.line())).unwrap_or_default();
        eprintln!("rio: internal error: {what}{at}");
    }));
    let parsed = cli::args::Cli::parse();
    match std::panic::catch_unwind(move || cli::dispatch(parsed)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("rio: {e}");
            ExitCode::from(e.exit_code())
        }
        Err(_) => ExitCode::from(1),
    }
}
