//! What can go wrong when simulating or writing a simulation.

use sensors::io::WriteError;

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A setting is out of range; the message names it.
    #[error("invalid simulator config: {0}")]
    Config(String),
    #[error("cannot parse simulator config: {0}")]
    Parse(#[from] toml::de::Error),
    #[error("cannot read simulator config {path}: {source}")]
    Read { path: String, source: std::io::Error },
    #[error(transparent)]
    Write(#[from] WriteError),
}
