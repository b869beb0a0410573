//! Errors of the framework. Nothing here panics on bad input: every failure is a value.

use thiserror::Error;

/// What can go wrong when using the state, the covariance or a model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FilterError {
    #[error("block handle {0} refers to a block that was removed (or never existed)")]
    StaleHandle(String),
    #[error("block '{name}' holds a {actual}, not a {requested}")]
    TypeMismatch { name: String, actual: &'static str, requested: &'static str },
    #[error("block '{0}' is not estimated (it is a fixed parameter) and has no covariance")]
    NotEstimated(String),
    #[error("block '{0}' is already estimated")]
    AlreadyEstimated(String),
    #[error("{what}: expected {expected}, got {actual}")]
    Dimension { what: String, expected: String, actual: String },
    #[error("block '{0}' appears twice in one operation")]
    DuplicateBlock(String),
    #[error("non-finite value in {0}")]
    NonFinite(String),
    #[error("{0} is not positive definite")]
    NotPositiveDefinite(String),
    #[error("the covariance is no longer positive semi-definite: {0}")]
    CovarianceBroken(String),
    #[error("{pool} is full ({capacity} entries)")]
    PoolFull { pool: String, capacity: usize },
    #[error("the observability constraint is off: no unobservable directions were given")]
    NoUnobservableDirections,
    #[error("model '{model}' failed: {message}")]
    Model { model: String, message: String },
}

pub type Result<T, E = FilterError> = std::result::Result<T, E>;

impl FilterError {
    /// A model's own failure (e.g. a point behind the sensor), named after the model.
    pub fn model(model: impl Into<String>, message: impl Into<String>) -> Self {
        FilterError::Model { model: model.into(), message: message.into() }
    }

    pub(crate) fn dim(what: impl Into<String>, expected: impl ToString, actual: impl ToString) -> Self {
        FilterError::Dimension { what: what.into(), expected: expected.to_string(), actual: actual.to_string() }
    }
}
