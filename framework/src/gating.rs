//! Chi-squared gating of measurement updates, and what it reports.

use crate::{chi2, FilterError, Result};
use serde::{Deserialize, Serialize};

fn valid_probability(probability: f64) -> Result<f64> {
    if probability > 0.0 && probability <= 1.0 {
        Ok(probability)
    } else {
        Err(FilterError::GateProbability(probability))
    }
}

/// How an update is tested before it is applied.
///
/// The statistic of a group of rows g is the squared Mahalanobis distance of
/// its residual, `r_gᵀ S_gg⁻¹ r_g` with `S = H P Hᵀ + R`; the group passes if
/// the statistic is at most the chi-squared quantile of `probability` with as
/// many degrees of freedom as the group has rows.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "mode", rename_all = "snake_case")]
pub enum Gating {
    /// Apply every row.
    Off,
    /// One test on the whole measurement: all rows or none.
    Whole {
        /// Probability of the chi-squared quantile used as the threshold (e.g. 0.99).
        probability: f64,
    },
    /// One test per row group (see [`Linearization::groups`](crate::Linearization));
    /// the passing groups are then applied together.
    PerGroup {
        /// Probability of the chi-squared quantile used as each group's threshold (e.g. 0.99).
        probability: f64,
    },
}

impl Default for Gating {
    fn default() -> Self {
        Gating::Whole { probability: 0.99 }
    }
}

impl Gating {
    /// One test on the whole measurement at `probability`, which must be in `(0, 1]`.
    pub fn whole(probability: f64) -> Result<Self> {
        Ok(Gating::Whole { probability: valid_probability(probability)? })
    }

    /// One test per row group at `probability`, which must be in `(0, 1]`.
    pub fn per_group(probability: f64) -> Result<Self> {
        Ok(Gating::PerGroup { probability: valid_probability(probability)? })
    }

    /// The gating itself, or the error of a probability outside `(0, 1]` (a gating built
    /// as a literal: 99 for 99 % would otherwise open the gate, 0 reject everything).
    pub fn validated(self) -> Result<Self> {
        match self {
            Gating::Off => Ok(self),
            Gating::Whole { probability } | Gating::PerGroup { probability } => {
                valid_probability(probability).map(|_| self)
            }
        }
    }

    /// The threshold for a group of `dof` rows (infinite when gating is off).
    pub fn threshold(&self, dof: usize) -> f64 {
        match *self {
            Gating::Off => f64::INFINITY,
            Gating::Whole { probability } | Gating::PerGroup { probability } => chi2::quantile_cached(probability, dof),
        }
    }
}

/// The test of one group of rows.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupVerdict {
    /// First row of the group in the model's measurement vector.
    pub first_row: usize,
    /// Number of rows in the group: the test's degrees of freedom.
    pub rows: usize,
    /// Squared Mahalanobis distance `r_gᵀ S_gg⁻¹ r_g` (NaN when gating is off).
    pub statistic: f64,
    /// Chi-squared quantile of the gating probability with `rows` degrees of freedom.
    pub threshold: f64,
    /// Whether the statistic is at most the threshold.
    pub accepted: bool,
}

/// What one update did: returned by [`Filter::update`](crate::Filter::update) so
/// callers can log and count.
#[derive(Clone, Debug, PartialEq)]
pub struct UpdateReport {
    /// The measurement model's name.
    pub model: String,
    /// Rows of the measurement (m).
    pub rows: usize,
    /// Rows of the accepted groups: those applied.
    pub accepted_rows: usize,
    /// One verdict per group tested (one for `Whole`, none for `Off`).
    pub groups: Vec<GroupVerdict>,
    /// Whether the state and covariance changed.
    pub applied: bool,
}

impl UpdateReport {
    /// Number of groups that failed the test.
    pub fn rejected_groups(&self) -> usize {
        self.groups.iter().filter(|g| !g.accepted).count()
    }
    /// Number of groups that passed the test.
    pub fn accepted_groups(&self) -> usize {
        self.groups.iter().filter(|g| g.accepted).count()
    }
}
