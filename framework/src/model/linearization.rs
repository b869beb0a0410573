//! What a measurement model returns: residual, compact Jacobians, noise, gating groups.

use crate::error::{FilterError, Result};
use crate::state::AnyBlockId;
use nalgebra::{DMatrix, DVector, Dim, Matrix, RawStorage};

/// The Jacobian of the measurement with respect to one block's error (m x dof).
#[derive(Clone, Debug, PartialEq)]
pub struct BlockJacobian {
    /// The block the Jacobian is taken with respect to.
    pub block: AnyBlockId,
    /// `H_b`, m x dof of the block.
    pub h: DMatrix<f64>,
}

/// Measurement noise covariance R.
#[derive(Clone, Debug, PartialEq)]
pub enum Noise {
    /// Independent rows: the variances.
    Diagonal(DVector<f64>),
    /// A full m x m covariance.
    Full(DMatrix<f64>),
}

impl Noise {
    /// R as a dense m x m matrix.
    pub fn to_matrix(&self) -> DMatrix<f64> {
        match self {
            Noise::Diagonal(v) => DMatrix::from_diagonal(v),
            Noise::Full(m) => m.clone(),
        }
    }
}

/// A measurement model evaluated at the current state.
///
/// Conventions (docs/framework.md):
/// * `residual` is `r = z ⊟ h(x)`: measured minus predicted (on the measurement's
///   manifold if it has one).
/// * The Jacobian of block b is `H_b = −∂r(x ⊞ δ)/∂δ_b` at δ = 0, i.e. `∂h/∂δ_b` for
///   a vector-valued measurement, so that `r(x ⊞ δ) ≈ r − Σ_b H_b δ_b`.
/// * Blocks the measurement does not depend on are simply not listed.
/// * `groups` are the row counts of the units that gating tests one by one
///   (`Gating::PerGroup`), e.g. one row per radar point; they sum to m.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearization {
    /// `r = z ⊟ h(x)`, m rows.
    pub residual: DVector<f64>,
    /// One Jacobian per block the measurement depends on.
    pub jacobians: Vec<BlockJacobian>,
    /// The measurement noise covariance R (m x m).
    pub noise: Noise,
    /// Row counts of the gating groups, in row order.
    pub groups: Vec<usize>,
}

impl Linearization {
    /// An m-row linearisation with zero residual, no Jacobians, zero noise and one group.
    pub fn new(rows: usize) -> Self {
        Linearization {
            residual: DVector::zeros(rows),
            jacobians: Vec::new(),
            noise: Noise::Diagonal(DVector::zeros(rows)),
            groups: vec![rows],
        }
    }

    /// Same, with the rows split into groups of `group_rows` for per-group gating.
    pub fn with_groups_of(rows: usize, group_rows: usize) -> Self {
        let mut l = Self::new(rows);
        l.groups = vec![group_rows.max(1); rows / group_rows.max(1)];
        l
    }

    /// Number of measurement rows m.
    pub fn rows(&self) -> usize {
        self.residual.len()
    }

    /// Writes `h` (r x dof) into the Jacobian of `block` at rows `row..row + r`,
    /// creating that block's m x dof Jacobian (zeros) on first use.
    pub fn set_jacobian<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        block: impl Into<AnyBlockId>,
        row: usize,
        h: &Matrix<f64, R, C, S>,
    ) {
        let block = block.into();
        let m = self.rows();
        let pos = match self.jacobians.iter().position(|j| j.block == block) {
            Some(p) => p,
            None => {
                self.jacobians.push(BlockJacobian { block, h: DMatrix::zeros(m, h.ncols()) });
                self.jacobians.len() - 1
            }
        };
        let target = &mut self.jacobians[pos].h;
        for c in 0..h.ncols() {
            for r in 0..h.nrows() {
                target[(row + r, c)] = h[(r, c)];
            }
        }
    }

    /// The Jacobian of `block`, if the model listed it.
    pub fn jacobian(&self, block: impl Into<AnyBlockId>) -> Option<&DMatrix<f64>> {
        let block = block.into();
        self.jacobians.iter().find(|j| j.block == block).map(|j| &j.h)
    }

    /// Sets the noise variance of one row (diagonal noise).
    pub fn set_variance(&mut self, row: usize, variance: f64) {
        match &mut self.noise {
            Noise::Diagonal(v) => v[row] = variance,
            Noise::Full(m) => m[(row, row)] = variance,
        }
    }

    /// Sets an r x r noise block at rows `row..row + r` (switches to full noise).
    pub fn set_noise_block<R: Dim, C: Dim, S: RawStorage<f64, R, C>>(
        &mut self,
        row: usize,
        cov: &Matrix<f64, R, C, S>,
    ) {
        if let Noise::Diagonal(v) = &self.noise {
            self.noise = Noise::Full(DMatrix::from_diagonal(v));
        }
        if let Noise::Full(m) = &mut self.noise {
            for c in 0..cov.ncols() {
                for r in 0..cov.nrows() {
                    m[(row + r, row + c)] = cov[(r, c)];
                }
            }
        }
    }

    /// Checks shapes and finiteness; `name` is the model's, for the message.
    pub fn validate(&self, name: &str, dof_of: impl Fn(AnyBlockId) -> Result<usize>) -> Result<()> {
        let m = self.rows();
        let bad = |what: String, e: String, a: String| FilterError::Dimension {
            what: format!("model '{name}': {what}"),
            expected: e,
            actual: a,
        };
        for (i, j) in self.jacobians.iter().enumerate() {
            let dof = dof_of(j.block)?;
            if j.h.nrows() != m || j.h.ncols() != dof {
                return Err(bad(
                    format!("Jacobian {i}"),
                    format!("{m} x {dof}"),
                    format!("{} x {}", j.h.nrows(), j.h.ncols()),
                ));
            }
            if self.jacobians[..i].iter().any(|o| o.block == j.block) {
                return Err(FilterError::DuplicateBlock(format!("{} in model '{name}'", j.block)));
            }
            if !j.h.iter().all(|v| v.is_finite()) {
                return Err(FilterError::NonFinite(format!("Jacobian {i} of model '{name}'")));
            }
        }
        match &self.noise {
            Noise::Diagonal(v) if v.len() != m => return Err(bad("noise".into(), m.to_string(), v.len().to_string())),
            Noise::Full(r) if r.nrows() != m || r.ncols() != m => {
                return Err(bad("noise".into(), format!("{m} x {m}"), format!("{} x {}", r.nrows(), r.ncols())))
            }
            _ => {}
        }
        let noise_ok = match &self.noise {
            Noise::Diagonal(v) => v.iter().all(|x| x.is_finite() && *x >= 0.0),
            Noise::Full(r) => r.iter().all(|x| x.is_finite()),
        };
        if !noise_ok {
            return Err(FilterError::NonFinite(format!("noise of model '{name}' (or a negative variance)")));
        }
        if !self.residual.iter().all(|v| v.is_finite()) {
            return Err(FilterError::NonFinite(format!("residual of model '{name}'")));
        }
        if self.groups.iter().sum::<usize>() != m || self.groups.contains(&0) {
            return Err(bad(
                "gating groups".into(),
                format!("positive sizes summing to {m}"),
                format!("{:?}", self.groups),
            ));
        }
        Ok(())
    }
}
