//! The unobservable directions N of the linearised error-state system, for the
//! observability-constrained (OC) update (Huang, Mourikis, Roumeliotis 2010;
//! Hesch et al. 2014).
//!
//! N is n x k: one row per error-state dimension, one column per direction in
//! which the true system is invariant (e.g. global position and yaw of inertial
//! odometry). [`Filter`](crate::Filter) keeps it in step with the layout and the
//! linearised dynamics through every operation, and projects each measurement
//! Jacobian onto `H N = 0` before gating and updating (`unobservable/project.rs`).
//! docs/framework.md derives each rule.

mod project;

use crate::covariance::{transform_segment, BlockTransforms};
use crate::error::{FilterError, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use std::ops::Range;

/// Columns of N whose part on the measured blocks is at most this fraction of the
/// largest such column (after removing what the other columns already span) count
/// as zero: N restricted to a measurement is often rank-deficient.
pub const RANK_TOLERANCE: f64 = 1e-9;

/// The unobservable directions N (error-state dim x k), kept by a
/// [`Filter`](crate::Filter) once [`set_unobservable_directions`](crate::Filter::set_unobservable_directions)
/// switched the observability constraint on. Read it here; it changes only
/// through the filter's operations.
#[derive(Clone, Debug)]
pub struct UnobservableDirections {
    n: Mat<f64>,
    scratch: project::Scratch,
}

impl UnobservableDirections {
    /// N with `dim` zero rows and `k` columns.
    pub(crate) fn zeros(dim: usize, k: usize) -> Self {
        UnobservableDirections { n: Mat::zeros(dim, k), scratch: project::Scratch::default() }
    }

    /// The whole of N (error-state dim x k), rows in error-state order.
    pub fn matrix(&self) -> MatRef<'_, f64> {
        self.n.as_ref()
    }

    /// The rows `range` of N (one block's, from `State::error_range`).
    pub fn rows(&self, range: Range<usize>) -> Result<MatRef<'_, f64>> {
        if range.start > range.end || range.end > self.dim() {
            return Err(FilterError::dim(
                "rows of the unobservable directions",
                format!("within 0..{}", self.dim()),
                format!("{range:?}"),
            ));
        }
        Ok(self.n.as_ref().subrows(range.start, range.len()))
    }

    /// Number of directions k (columns of N).
    pub fn directions(&self) -> usize {
        self.n.ncols()
    }

    /// Number of rows (the error-state dimension).
    pub fn dim(&self) -> usize {
        self.n.nrows()
    }

    /// Overwrites the rows starting at `start` with `rows` (d x k).
    pub(crate) fn set_rows(&mut self, start: usize, rows: impl Fn(usize, usize) -> f64, d: usize) {
        for c in 0..self.directions() {
            for r in 0..d {
                self.n[(start + r, c)] = rows(r, c);
            }
        }
    }

    /// Appends `d` zero rows: a new block independent of the gauge.
    pub(crate) fn append_zeros(&mut self, d: usize) {
        let (n, k) = (self.dim(), self.directions());
        self.n.resize_with(n + d, k, |_, _| 0.0);
    }

    /// Appends the rows of a block with error `δy = J δx[index] + w`: `J N[index, :]`.
    /// The noise w does not enter N: it is not a gauge motion.
    pub(crate) fn augment(&mut self, index: &[usize], j: MatRef<'_, f64>) {
        let (n, k, d) = (self.dim(), self.directions(), j.nrows());
        let sources = Mat::from_fn(index.len(), k, |r, c| self.n[(index[r], c)]);
        self.append_zeros(d);
        matmul(self.n.as_mut().subrows_mut(n, d), Accum::Replace, j, sources.as_ref(), 1.0, Par::Seq);
    }

    /// Appends copies of the rows at `index` (stochastic cloning).
    pub(crate) fn duplicate(&mut self, index: &[usize]) {
        let n = self.dim();
        self.append_zeros(index.len());
        for c in 0..self.directions() {
            let col = self.n.col_as_slice_mut(c);
            for (r, &src) in index.iter().enumerate() {
                col[n + r] = col[src];
            }
        }
    }

    /// Deletes the rows `range` (marginalisation, or a block no longer estimated).
    pub(crate) fn remove(&mut self, range: Range<usize>) {
        let (n, k) = (self.dim(), self.directions());
        for c in 0..k {
            self.n.col_as_slice_mut(c).copy_within(range.end..n, range.start);
        }
        self.n.truncate(n - range.len(), k);
    }

    /// Propagation: `N[index, :] ← Φ N[index, :]` (Φ over the sorted `index`). Unlike
    /// the covariance nothing is deferred: the rows outside `index` do not change.
    pub(crate) fn propagate(&mut self, index: &[usize], phi: MatRef<'_, f64>) {
        let k = self.directions();
        let s = &mut self.scratch;
        s.gathered.resize_with(index.len(), k, |_, _| 0.0);
        s.product.resize_with(index.len(), k, |_, _| 0.0);
        for c in 0..k {
            for (r, &i) in index.iter().enumerate() {
                s.gathered[(r, c)] = self.n[(i, c)];
            }
        }
        matmul(s.product.as_mut(), Accum::Replace, phi, s.gathered.as_ref(), 1.0, Par::Seq);
        for c in 0..k {
            for (r, &i) in index.iter().enumerate() {
                self.n[(i, c)] = s.product[(r, c)];
            }
        }
    }

    /// The error reset after an update: `N[b, :] ← G_b N[b, :]` for each listed block
    /// (`BlockTransforms`), as the covariance gets `G P Gᵀ`, so that the
    /// information along N, `Nᵀ P⁻¹ N`, is unchanged by the reset.
    pub(crate) fn apply_block_transforms(&mut self, transforms: &BlockTransforms) {
        let mut buf = vec![0.0; transforms.max_dof()];
        for c in 0..self.directions() {
            let col = self.n.col_as_slice_mut(c);
            for (start, d, g) in transforms.iter() {
                transform_segment(&mut col[start..start + d], g, &mut buf);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbered(dim: usize, k: usize) -> UnobservableDirections {
        let mut u = UnobservableDirections::zeros(dim, k);
        u.set_rows(0, |r, c| (10 * r + c) as f64, dim);
        u
    }

    #[test]
    fn remove_deletes_rows_and_keeps_the_order_of_the_rest() {
        let mut u = numbered(6, 2);
        u.remove(1..3);
        let col0: Vec<f64> = (0..4).map(|r| u.matrix()[(r, 0)]).collect();
        assert_eq!(col0, [0.0, 30.0, 40.0, 50.0]);
        assert_eq!(u.matrix()[(3, 1)], 51.0);
    }

    #[test]
    fn duplicate_copies_rows_in_the_order_given() {
        let mut u = numbered(3, 2);
        u.duplicate(&[2, 0]);
        assert_eq!(u.dim(), 5);
        assert_eq!((u.matrix()[(3, 1)], u.matrix()[(4, 1)]), (21.0, 1.0));
    }

    #[test]
    fn augment_maps_the_source_rows_and_propagate_only_the_index() {
        let mut u = numbered(3, 2);
        let j = Mat::from_fn(1, 2, |_, c| [2.0, -1.0][c]);
        u.augment(&[0, 2], j.as_ref());
        assert_eq!(u.matrix()[(3, 0)], 2.0 * 0.0 - 20.0);
        assert_eq!(u.matrix()[(3, 1)], 2.0 * 1.0 - 21.0);
        let phi = Mat::from_fn(2, 2, |r, c| [[0.0, 1.0], [1.0, 0.0]][r][c]);
        u.propagate(&[1, 3], phi.as_ref()); // swaps rows 1 and 3
        assert_eq!((u.matrix()[(1, 0)], u.matrix()[(3, 0)]), (-20.0, 10.0));
        assert_eq!(u.matrix()[(2, 0)], 20.0);
    }
}
