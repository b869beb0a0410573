//! The command's errors and their exit codes: 2 for bad input or usage (a bad path, an
//! unreadable or malformed file, a missing topic), 1 for an internal failure.

use std::fmt;

/// A failure of the command, printed as one line `rio: <message>` on stderr.
#[derive(Debug)]
pub enum CliError {
    /// Bad input or usage: exit code 2.
    Input(String),
    /// Something went wrong inside: exit code 1.
    Internal(String),
}

impl CliError {
    pub fn input(message: impl fmt::Display) -> Self {
        CliError::Input(message.to_string())
    }

    pub fn internal(message: impl fmt::Display) -> Self {
        CliError::Internal(message.to_string())
    }

    /// The process exit code.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Internal(_) => 1,
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Multi-line messages (e.g. from a TOML parser) are folded into the one line.
        let m = match self {
            CliError::Input(m) | CliError::Internal(m) => m,
        };
        let one_line: Vec<&str> = m.lines().map(str::trim).filter(|l| !l.is_empty()).collect();
        f.write_str(&one_line.join(" "))
    }
}

impl From<sensors::io::ReadError> for CliError {
    fn from(e: sensors::io::ReadError) -> Self {
        CliError::input(e)
    }
}

impl From<sensors::io::WriteError> for CliError {
    fn from(e: sensors::io::WriteError) -> Self {
        CliError::input(e)
    }
}

impl From<rio_sim::SimError> for CliError {
    fn from(e: rio_sim::SimError) -> Self {
        CliError::input(e)
    }
}

pub type CliResult<T> = Result<T, CliError>;
