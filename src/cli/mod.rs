//! The `rio` command line: argument definitions, the subcommands and their output.
//! docs/cli.md is the user's reference.

pub mod args;
pub mod error;
pub mod eval;
pub mod fly;
pub mod live;
pub mod montecarlo;
pub mod output;
pub mod progress;
pub mod reports;
pub mod run;
pub mod samples_csv;
pub mod scans_csv;
pub mod simulate;
pub mod summary;

use args::{Cli, Command, RunArgs};
use error::CliResult;

/// Runs the parsed command line.
pub fn dispatch(cli: Cli) -> CliResult<()> {
    match cli.command {
        // No subcommand: the built-in mission, as `rio run` without INPUT.
        None => run::run_command(&RunArgs::builtin(cli.seed, cli.out)),
        Some(Command::Run(a)) => run::run_command(&a),
        Some(Command::Simulate(a)) => simulate::simulate_command(&a),
        Some(Command::Eval(a)) => eval::eval_command(&a),
        Some(Command::Montecarlo(a)) => montecarlo::montecarlo_command(&a),
        Some(Command::Fly(a)) => fly::fly_command(&a),
        Some(Command::Live(a)) => live::live_command(&a),
    }
}

/// Prints `text` on stdout; a closed pipe (e.g. `rio | head`) is not an error.
pub fn print_stdout(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(text.as_bytes()).and_then(|()| out.flush());
}
