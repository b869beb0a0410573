//! Why an evaluation could not be computed.

use thiserror::Error;

/// Bad input to [`crate::evaluate`]; the evaluation never panics on it.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EvalError {
    #[error("the {0} trajectory is empty")]
    Empty(&'static str),
    #[error("the {which} trajectory has a non-finite value at pose {index}")]
    NonFinite { which: &'static str, index: usize },
    #[error("the {which} trajectory's timestamps decrease at pose {index}")]
    NotSorted { which: &'static str, index: usize },
    #[error("no ground-truth pose has an estimate within {max_diff_s} s (no overlapping timestamps?)")]
    NoOverlap { max_diff_s: f64 },
    #[error("only {got} ground-truth poses matched an estimate; at least {needed} are needed")]
    TooFewPairs { needed: usize, got: usize },
    #[error("{got} covariances given for {expected} estimates (they must be aligned)")]
    CovarianceLength { expected: usize, got: usize },
    #[error("the {which} covariance of estimate {index} is not symmetric positive definite")]
    CovarianceNotPositiveDefinite { which: &'static str, index: usize },
    #[error("invalid option: {0}")]
    InvalidOption(String),
}
