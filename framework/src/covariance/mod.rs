//! The error-state covariance and every operation that changes it.
//!
//! Like OpenVINS's `StateHelper`, all changes to P go through this module:
//! propagation of a subset of blocks, gated updates with compact Jacobians,
//! augmentation and marginalisation. Each operation touches only the rows and
//! columns of the blocks involved:
//!
//! | operation | work |
//! |---|---|
//! | propagate k of n dims | O(k³) per step, plus O(k² n) once per flush |
//! | update, m rows over k dims | O(n k m + n² m) |
//! | augment d dims from k dims | O(d k n) |
//! | marginalise | O(n²) copies, no arithmetic |
//!
//! Propagation is deferred: the block being propagated (`P_aa`) is updated at
//! every step, while the cross-covariance with everything else (`P_ab`, which
//! evolves only as `Φ P_ab` because the other blocks do not move) waits for
//! the product of the transitions and is brought up to date once, before any
//! operation that reads it. docs/framework.md derives why this is exact.

mod augment;
mod propagate;
mod update;

pub(crate) use update::{transform_segment, BlockTransforms};
pub use update::{UpdateForm, UpdateScratch};

use crate::error::{FilterError, Result};
use faer::Mat;

/// A symmetric positive semi-definite error-state covariance.
#[derive(Clone, Debug)]
pub struct Covariance {
    p: Mat<f64>,
    pending: Option<propagate::Pending>,
    /// The buffers of the last flushed propagation, for the next one.
    spare: Option<propagate::Pending>,
}

impl Default for Covariance {
    fn default() -> Self {
        Covariance { p: Mat::zeros(0, 0), pending: None, spare: None }
    }
}

impl Covariance {
    /// Dimension n of the (square) matrix.
    pub fn dim(&self) -> usize {
        self.p.nrows()
    }

    /// The full matrix, with any deferred propagation applied first.
    pub fn matrix(&mut self) -> faer::MatRef<'_, f64> {
        self.flush();
        self.p.as_ref()
    }

    /// One entry, with any deferred propagation applied first.
    pub fn get(&mut self, row: usize, col: usize) -> f64 {
        self.flush();
        self.p[(row, col)]
    }

    /// The diagonal. Valid without a flush: deferred propagation only delays cross terms.
    pub fn diagonal(&self) -> Vec<f64> {
        (0..self.dim()).map(|i| self.p[(i, i)]).collect()
    }

    /// One diagonal entry, `P[i, i]`. Valid without a flush, as [`Covariance::diagonal`].
    pub fn variance(&self, i: usize) -> f64 {
        self.p[(i, i)]
    }

    /// The sub-matrix `P[rows, cols]` for index lists. Reads only what is up to date,
    /// flushing when the request needs deferred cross terms.
    pub fn select(&mut self, rows: &[usize], cols: &[usize]) -> Mat<f64> {
        if let Some(p) = &self.pending {
            let inside = |i: &usize| p.index.binary_search(i).is_ok();
            let all_in = rows.iter().all(inside) && cols.iter().all(inside);
            let all_out = rows.iter().all(|i| !inside(i)) && cols.iter().all(|i| !inside(i));
            if !(all_in || all_out) {
                self.flush();
            }
        }
        Mat::from_fn(rows.len(), cols.len(), |i, j| self.p[(rows[i], cols[j])])
    }

    /// Checks that P is finite, symmetric to a relative `1e-9`, and has a
    /// non-negative diagonal. (A full eigenvalue test is `min_eigenvalue`.)
    pub fn check(&mut self) -> Result<()> {
        self.flush();
        self.check_flushed()
    }

    fn check_flushed(&self) -> Result<()> {
        let n = self.dim();
        let scale = (0..n).map(|i| self.p[(i, i)].abs()).fold(0.0, f64::max).max(1e-300);
        for j in 0..n {
            for i in 0..n {
                let v = self.p[(i, j)];
                if !v.is_finite() {
                    return Err(FilterError::NonFinite(format!("covariance entry ({i}, {j})")));
                }
                if (v - self.p[(j, i)]).abs() > 1e-9 * scale {
                    return Err(FilterError::CovarianceBroken(format!("asymmetric at ({i}, {j})")));
                }
            }
            if self.p[(j, j)] < -1e-12 * scale {
                return Err(FilterError::CovarianceBroken(format!("negative variance {} at {j}", self.p[(j, j)])));
            }
        }
        Ok(())
    }

    /// Smallest eigenvalue of P (O(n³); for tests and diagnostics).
    pub fn min_eigenvalue(&mut self) -> f64 {
        self.flush();
        self.min_eigenvalue_flushed()
    }

    fn min_eigenvalue_flushed(&self) -> f64 {
        if self.dim() == 0 {
            return 0.0;
        }
        match self.p.self_adjoint_eigenvalues(faer::Side::Lower) {
            Ok(ev) => ev.into_iter().fold(f64::INFINITY, f64::min),
            Err(_) => f64::NAN,
        }
    }

    /// Makes P exactly symmetric by averaging it with its transpose.
    pub(crate) fn symmetrize(&mut self) {
        let n = self.dim();
        for j in 0..n {
            for i in (j + 1)..n {
                let v = 0.5 * (self.p[(i, j)] + self.p[(j, i)]);
                self.p[(i, j)] = v;
                self.p[(j, i)] = v;
            }
        }
    }

    /// Removes the rows and columns `range` (marginalisation of a Gaussian is
    /// deletion). Copies in place, column by column (memmoves); no arithmetic.
    pub(crate) fn remove(&mut self, range: std::ops::Range<usize>) {
        self.flush();
        let n = self.dim();
        let d = range.len();
        for j in 0..n - d {
            let sj = if j < range.start { j } else { j + d };
            if sj != j {
                // Column sj (sj > j) moves to j: both live in one buffer, so the column is
                // moved whole, then its rows close up as in the columns that stay.
                let (left, right) = self.p.as_mut().split_at_col_mut(sj);
                left.col_mut(j).copy_from(right.col(0));
            }
            self.p.col_as_slice_mut(j).copy_within(range.end..n, range.start);
        }
        self.p.truncate(n - d, n - d);
    }
}

/// A filter's covariance, read-only and up to date (every deferred propagation applied):
/// what [`Filter::covariance`](crate::Filter::covariance) returns. The filter's P changes
/// only through the filter's own operations, which change the state and its layout with
/// it; [`CovarianceView::to_owned`] gives a standalone copy to experiment on.
///
/// ```compile_fail
/// // The filter's covariance cannot be changed behind its state's back:
/// let mut f = eskf::Filter::new();
/// let p: &mut eskf::Covariance = f.covariance();
/// ```
#[derive(Clone, Copy, Debug)]
pub struct CovarianceView<'a> {
    cov: &'a Covariance,
}

impl<'a> CovarianceView<'a> {
    /// `cov` with nothing deferred.
    pub(crate) fn new(cov: &'a Covariance) -> Self {
        debug_assert!(cov.pending.is_none(), "a view is of a flushed covariance");
        CovarianceView { cov }
    }

    /// Dimension n of the (square) matrix.
    pub fn dim(&self) -> usize {
        self.cov.dim()
    }

    /// The full matrix.
    pub fn matrix(&self) -> faer::MatRef<'a, f64> {
        self.cov.p.as_ref()
    }

    /// One entry.
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.cov.p[(row, col)]
    }

    /// The diagonal.
    pub fn diagonal(&self) -> Vec<f64> {
        self.cov.diagonal()
    }

    /// The sub-matrix `P[rows, cols]` for index lists.
    pub fn select(&self, rows: &[usize], cols: &[usize]) -> Mat<f64> {
        Mat::from_fn(rows.len(), cols.len(), |i, j| self.cov.p[(rows[i], cols[j])])
    }

    /// [`Covariance::check`].
    pub fn check(&self) -> Result<()> {
        self.cov.check_flushed()
    }

    /// [`Covariance::min_eigenvalue`].
    pub fn min_eigenvalue(&self) -> f64 {
        self.cov.min_eigenvalue_flushed()
    }

    /// A standalone copy, no longer the filter's.
    pub fn to_owned(&self) -> Covariance {
        self.cov.clone()
    }
}
