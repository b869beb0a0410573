//! Augmentation: appending a block whose error is a linear function of existing
//! errors plus independent noise.

use super::Covariance;
use crate::error::{FilterError, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

impl Covariance {
    /// Appends d new dimensions with error `δy = J δx[index] + w`, `w ~ N(0, noise)`:
    ///
    /// ```text
    /// P_yy = J P[index, index] Jᵀ + noise,    P_y· = J P[index, ·]
    /// ```
    ///
    /// `j` is d x k with k = `index.len()`; `noise` is d x d (e.g. `G R Gᵀ` for a
    /// landmark initialised from a measurement with noise R). `index` may be empty
    /// (a block independent of the state, with covariance `noise`).
    pub fn augment(&mut self, index: &[usize], j: MatRef<'_, f64>, noise: Option<MatRef<'_, f64>>) -> Result<()> {
        let n = self.dim();
        let d = j.nrows();
        if j.ncols() != index.len() {
            return Err(FilterError::dim("augmentation Jacobian columns", index.len(), j.ncols()));
        }
        if let Some(r) = noise {
            if r.nrows() != d || r.ncols() != d {
                return Err(FilterError::dim(
                    "augmentation noise",
                    format!("{d} x {d}"),
                    format!("{} x {}", r.nrows(), r.ncols()),
                ));
            }
        }
        if index.iter().any(|&i| i >= n) {
            return Err(FilterError::dim("augmentation index", format!("below {n}"), format!("{index:?}")));
        }
        let finite = |m: MatRef<'_, f64>| (0..m.ncols()).all(|c| (0..m.nrows()).all(|r| m[(r, c)].is_finite()));
        if !finite(j) || noise.is_some_and(|r| !finite(r)) {
            return Err(FilterError::NonFinite("augmentation Jacobian or noise".into()));
        }
        self.flush();
        // J P[index, ·]  (d x n)
        let rows = Mat::from_fn(index.len(), n, |i, c| self.p[(index[i], c)]);
        let mut jp = Mat::<f64>::zeros(d, n);
        matmul(jp.as_mut(), Accum::Replace, j, rows.as_ref(), 1.0, Par::Seq);
        // J P[index, index] Jᵀ + noise  (d x d)
        let jp_idx = Mat::from_fn(d, index.len(), |r, c| jp[(r, index[c])]);
        let mut pyy = match noise {
            Some(r) => r.to_owned(),
            None => Mat::zeros(d, d),
        };
        matmul(pyy.as_mut(), Accum::Add, jp_idx.as_ref(), j.transpose(), 1.0, Par::Seq);
        self.grow(d);
        for c in 0..n {
            for r in 0..d {
                self.p[(n + r, c)] = jp[(r, c)];
                self.p[(c, n + r)] = jp[(r, c)];
            }
        }
        for c in 0..d {
            for r in 0..d {
                self.p[(n + r, n + c)] = 0.5 * (pyy[(r, c)] + pyy[(c, r)]);
            }
        }
        Ok(())
    }

    /// Appends an exact copy of the dimensions at `index` (stochastic cloning):
    /// the clone's rows and columns equal the sources', including every
    /// cross-covariance (e.g. with calibration blocks).
    pub fn duplicate(&mut self, index: &[usize]) -> Result<()> {
        let n = self.dim();
        if index.iter().any(|&i| i >= n) {
            return Err(FilterError::dim("clone index", format!("below {n}"), format!("{index:?}")));
        }
        self.flush();
        let d = index.len();
        self.grow(d);
        for c in 0..n {
            for (r, &src) in index.iter().enumerate() {
                let v = self.p[(src, c)];
                self.p[(n + r, c)] = v;
                self.p[(c, n + r)] = v;
            }
        }
        for (c, &sc) in index.iter().enumerate() {
            for (r, &sr) in index.iter().enumerate() {
                self.p[(n + r, n + c)] = self.p[(sr, sc)];
            }
        }
        Ok(())
    }

    /// Appends d dimensions with covariance `prior` and no correlation (a new,
    /// independent block).
    pub fn append_independent(&mut self, prior: MatRef<'_, f64>) -> Result<()> {
        self.augment(&[], Mat::<f64>::zeros(prior.nrows(), 0).as_ref(), Some(prior))
    }

    fn grow(&mut self, d: usize) {
        let n = self.dim();
        self.p.resize_with(n + d, n + d, |_, _| 0.0);
    }
}
