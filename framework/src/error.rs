//! Errors of the framework. Nothing here panics on bad input: every failure is a value.

use thiserror::Error;

/// What can go wrong when using the state, the covariance or a model.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum FilterError {
    /// The handle's block was removed (or never existed); names the handle.
    #[error("block handle {0} refers to a block that was removed (or never existed)")]
    StaleHandle(String),
    #[error("block '{name}' holds a {actual}, not a {requested}")]
    /// A handle used with a manifold type other than its block's.
    TypeMismatch {
        /// The block's name.
        name: String,
        /// Type name of the block's value.
        actual: &'static str,
        /// Type name the handle asked for.
        requested: &'static str,
    },
    /// A fixed parameter where error-state rows are needed; names the block.
    #[error("block '{0}' is not estimated (it is a fixed parameter) and has no covariance")]
    NotEstimated(String),
    /// Estimation switched on for a block that is already estimated; names the block.
    #[error("block '{0}' is already estimated")]
    AlreadyEstimated(String),
    #[error("{what}: expected {expected}, got {actual}")]
    /// A vector or matrix of the wrong size.
    Dimension {
        /// What is sized wrongly.
        what: String,
        /// The size expected.
        expected: String,
        /// The size given.
        actual: String,
    },
    /// One block listed twice in one operation (a model's Jacobians, clone sources); names it.
    #[error("block '{0}' appears twice in one operation")]
    DuplicateBlock(String),
    /// A NaN or infinity in an input or a result; names where.
    #[error("non-finite value in {0}")]
    NonFinite(String),
    /// A matrix that must be positive definite is not (an innovation covariance, a prior); names it.
    #[error("{0} is not positive definite")]
    NotPositiveDefinite(String),
    /// [`Covariance::check`](crate::Covariance::check) found P asymmetric or with a negative variance.
    #[error("the covariance is no longer positive semi-definite: {0}")]
    CovarianceBroken(String),
    #[error("{pool} is full ({capacity} entries)")]
    /// [`LandmarkPool::insert`](crate::LandmarkPool::insert) into a full pool.
    PoolFull {
        /// The pool's name.
        pool: String,
        /// The pool's capacity, in landmarks.
        capacity: usize,
    },
    /// A gate probability outside `(0, 1]`.
    #[error("gate probability {0} is not in (0, 1]")]
    GateProbability(f64),
    /// A block's rows of N asked for or set while the observability constraint is off.
    #[error("the observability constraint is off: no unobservable directions were given")]
    NoUnobservableDirections,
    #[error("model '{model}' failed: {message}")]
    /// A model's own failure (see [`FilterError::model`]).
    Model {
        /// The model's name.
        model: String,
        /// What went wrong.
        message: String,
    },
}

/// The framework's result; the error defaults to [`FilterError`].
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
