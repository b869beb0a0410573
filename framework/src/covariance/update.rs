//! The gated EKF update with a compact Jacobian.
//!
//! With `H_c` (m x k) the Jacobian over the k error-state columns at `index`:
//!
//! ```text
//! P Hᵀ = P[:, index] H_cᵀ                       (n x m, only k columns of P read)
//! S    = H_c (P Hᵀ)[index, :] + R               (m x m)
//! S    = L Lᵀ                                   (Cholesky; never an explicit inverse)
//! X    = L⁻¹ (P Hᵀ)ᵀ,   y = L⁻¹ r
//! δx   = Xᵀ y            (= K r with K = P Hᵀ S⁻¹)
//! P   ← P − Xᵀ X         (= P − K S Kᵀ)
//! ```

use super::Covariance;
use crate::error::{FilterError, Result};
use crate::gating::{Gating, GroupVerdict};
use faer::linalg::matmul::matmul;
use faer::linalg::matmul::triangular::BlockStructure;
use faer::linalg::triangular_solve::{solve_lower_triangular_in_place, solve_upper_triangular_in_place};
use faer::{Accum, Mat, MatRef, Par, Side};
use serde::{Deserialize, Serialize};

/// How the covariance is updated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UpdateForm {
    /// `P ← P − Xᵀ X` with `X = L⁻¹ (P Hᵀ)ᵀ`: symmetric by construction, O(n² m).
    /// With the optimal gain it equals the Joseph form algebraically.
    #[default]
    Standard,
    /// `P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ`, the Joseph form, O(n³): robust
    /// to rounding in the gain, for small states or validation.
    Joseph,
}

/// Reusable buffers (kept by the filter to avoid allocations per update).
#[derive(Debug, Clone)]
pub struct UpdateScratch {
    cols: Mat<f64>,
}

impl Default for UpdateScratch {
    fn default() -> Self {
        UpdateScratch { cols: Mat::zeros(0, 0) }
    }
}

/// The outcome of [`Covariance::update`].
pub(crate) struct UpdateOutcome {
    pub(crate) dx: Option<Vec<f64>>,
    pub(crate) verdicts: Vec<GroupVerdict>,
    pub(crate) accepted_rows: usize,
}

/// The Cholesky factor of `s`; `what` names it in the error (built only then).
fn cholesky_lower(s: MatRef<'_, f64>, what: impl FnOnce() -> String) -> Result<Mat<f64>> {
    match s.llt(Side::Lower) {
        Ok(llt) => Ok(llt.L().to_owned()),
        Err(_) => Err(FilterError::NotPositiveDefinite(what())),
    }
}

/// `|L⁻¹ r|²`: the squared Mahalanobis distance for S = L Lᵀ.
fn mahalanobis2(l: MatRef<'_, f64>, r: &[f64]) -> f64 {
    let mut y = Mat::from_fn(r.len(), 1, |i, _| r[i]);
    solve_lower_triangular_in_place(l, y.as_mut(), Par::Seq);
    (0..r.len()).map(|i| y[(i, 0)] * y[(i, 0)]).sum()
}

impl Covariance {
    /// Gates and applies a linearised measurement. `index` lists the error-state
    /// column of each of the k columns of `h` (distinct, any order); `groups`
    /// gives the row counts of the gating groups (summing to m).
    ///
    /// Returns the correction δx to inject into the nominal state (`None` if no
    /// row passed). The covariance is already updated when this returns; the
    /// caller injects δx and applies the reset Jacobian.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn update(
        &mut self,
        index: &[usize],
        h: MatRef<'_, f64>,
        residual: &[f64],
        noise: MatRef<'_, f64>,
        groups: &[usize],
        gating: Gating,
        form: UpdateForm,
        scratch: &mut UpdateScratch,
    ) -> Result<UpdateOutcome> {
        let n = self.dim();
        let m = residual.len();
        let k = index.len();
        self.flush();

        // P Hᵀ from the k columns of P the model touches.
        scratch.cols.resize_with(n, k, |_, _| 0.0);
        for (c, &src) in index.iter().enumerate() {
            for r in 0..n {
                scratch.cols[(r, c)] = self.p[(r, src)];
            }
        }
        let mut pht = Mat::<f64>::zeros(n, m);
        matmul(pht.as_mut(), Accum::Replace, scratch.cols.as_ref(), h.transpose(), 1.0, Par::Seq);
        let pht_idx = Mat::from_fn(k, m, |r, c| pht[(index[r], c)]);
        let mut s = noise.to_owned();
        matmul(s.as_mut(), Accum::Add, h, pht_idx.as_ref(), 1.0, Par::Seq);

        // Gating.
        let mut verdicts = Vec::new();
        let accepted: Vec<usize> = match gating {
            Gating::Off => (0..m).collect(),
            Gating::Whole { .. } => {
                let l = cholesky_lower(s.as_ref(), || "innovation covariance S".into())?;
                let statistic = mahalanobis2(l.as_ref(), residual);
                let threshold = gating.threshold(m);
                let accepted = statistic <= threshold;
                verdicts.push(GroupVerdict { first_row: 0, rows: m, statistic, threshold, accepted });
                if accepted {
                    (0..m).collect()
                } else {
                    Vec::new()
                }
            }
            Gating::PerGroup { .. } => {
                let mut acc = Vec::with_capacity(m);
                let mut first = 0;
                for &len in groups {
                    let sg = s.as_ref().submatrix(first, first, len, len);
                    let l = cholesky_lower(sg, || format!("innovation covariance of rows {first}..{}", first + len))?;
                    let statistic = mahalanobis2(l.as_ref(), &residual[first..first + len]);
                    let threshold = gating.threshold(len);
                    let accepted = statistic <= threshold;
                    if accepted {
                        acc.extend(first..first + len);
                    }
                    verdicts.push(GroupVerdict { first_row: first, rows: len, statistic, threshold, accepted });
                    first += len;
                }
                acc
            }
        };
        let ma = accepted.len();
        if ma == 0 {
            return Ok(UpdateOutcome { dx: None, verdicts, accepted_rows: 0 });
        }

        // Restrict to the accepted rows.
        let all = ma == m;
        let sa = if all { s } else { Mat::from_fn(ma, ma, |i, j| s[(accepted[i], accepted[j])]) };
        let l = cholesky_lower(sa.as_ref(), || "innovation covariance S".into())?;
        // X = L⁻¹ (P Hᵀ)ᵀ  (ma x n), y = L⁻¹ r
        let mut x = Mat::from_fn(ma, n, |i, j| pht[(j, accepted[i])]);
        solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
        let mut y = Mat::from_fn(ma, 1, |i, _| residual[accepted[i]]);
        solve_lower_triangular_in_place(l.as_ref(), y.as_mut(), Par::Seq);
        let mut dx_m = Mat::<f64>::zeros(n, 1);
        matmul(dx_m.as_mut(), Accum::Replace, x.transpose(), y.as_ref(), 1.0, Par::Seq);
        let dx: Vec<f64> = (0..n).map(|i| dx_m[(i, 0)]).collect();
        if !dx.iter().all(|v| v.is_finite()) || !(0..n).all(|j| (0..ma).all(|i| x[(i, j)].is_finite())) {
            return Err(FilterError::NonFinite("Kalman gain".into()));
        }

        match form {
            UpdateForm::Standard => {
                // Only the lower triangle is computed (half the work), then mirrored,
                // so P stays exactly symmetric.
                faer::linalg::matmul::triangular::matmul(
                    self.p.as_mut(),
                    BlockStructure::TriangularLower,
                    Accum::Add,
                    x.transpose(),
                    BlockStructure::Rectangular,
                    x.as_ref(),
                    BlockStructure::Rectangular,
                    -1.0,
                    Par::Seq,
                );
                self.mirror_lower();
                return Ok(UpdateOutcome { dx: Some(dx), verdicts, accepted_rows: ma });
            }
            UpdateForm::Joseph => {
                // K = Xᵀ L⁻¹, i.e. Kᵀ = L⁻ᵀ X.
                let mut kt = x.clone();
                solve_upper_triangular_in_place(l.transpose(), kt.as_mut(), Par::Seq);
                let ha = Mat::from_fn(ma, k, |i, c| h[(accepted[i], c)]);
                let ra = Mat::from_fn(ma, ma, |i, j| noise[(accepted[i], accepted[j])]);
                let mut kh = Mat::<f64>::zeros(n, k);
                matmul(kh.as_mut(), Accum::Replace, kt.transpose(), ha.as_ref(), 1.0, Par::Seq);
                let mut a = Mat::<f64>::identity(n, n);
                for (c, &col) in index.iter().enumerate() {
                    for r in 0..n {
                        a[(r, col)] -= kh[(r, c)];
                    }
                }
                let mut ap = Mat::<f64>::zeros(n, n);
                matmul(ap.as_mut(), Accum::Replace, a.as_ref(), self.p.as_ref(), 1.0, Par::Seq);
                let mut kr = Mat::<f64>::zeros(n, ma);
                matmul(kr.as_mut(), Accum::Replace, kt.transpose(), ra.as_ref(), 1.0, Par::Seq);
                matmul(self.p.as_mut(), Accum::Replace, kr.as_ref(), kt.as_ref(), 1.0, Par::Seq);
                matmul(self.p.as_mut(), Accum::Add, ap.as_ref(), a.transpose(), 1.0, Par::Seq);
            }
        }
        self.symmetrize();
        Ok(UpdateOutcome { dx: Some(dx), verdicts, accepted_rows: ma })
    }

    /// `P ← G P Gᵀ` for a block-diagonal G that is the identity except on the listed
    /// blocks. This is the error reset after injecting a correction. Works on contiguous
    /// column slices for the rows and on the block's columns row by row: O(n Σd²).
    pub(crate) fn apply_block_transforms(&mut self, transforms: &mut BlockTransforms) {
        if transforms.is_empty() {
            return;
        }
        let n = self.dim();
        let BlockTransforms { blocks, g, buf, row, columns } = transforms;
        let max_d = blocks.iter().map(|b| b.1).max().unwrap_or(0);
        buf.resize(max_d, 0.0);
        row.resize(max_d, 0.0);
        let mut at = 0;
        for &(start, d) in blocks.iter() {
            let gb = &g[at..at + d * d];
            at += d * d;
            // Rows: P[b, c] ← G P[b, c] for every column c.
            for c in 0..n {
                transform_segment(&mut self.p.col_as_slice_mut(c)[start..start + d], gb, buf);
            }
            // Columns: P[r, b] ← G P[r, b] for every row r (P[·, b] Gᵀ), on a copy of the
            // block's d columns (d memcpys each way). The blocks are disjoint, so the order
            // of the passes does not matter.
            columns.resize(n * d, 0.0);
            for j in 0..d {
                columns[j * n..(j + 1) * n].copy_from_slice(self.p.col_as_slice(start + j));
            }
            match <&[f64; 9]>::try_from(gb) {
                Ok(g3) => transform_rows_3(columns, n, g3),
                Err(_) => {
                    let row = &mut row[..d];
                    for r in 0..n {
                        for (j, x) in row.iter_mut().enumerate() {
                            *x = columns[j * n + r];
                        }
                        transform_segment(row, gb, buf);
                        for (j, x) in row.iter().enumerate() {
                            columns[j * n + r] = *x;
                        }
                    }
                }
            }
            for j in 0..d {
                self.p.col_as_slice_mut(start + j).copy_from_slice(&columns[j * n..(j + 1) * n]);
            }
        }
    }

    /// Copies the strict lower triangle onto the upper one, in place.
    fn mirror_lower(&mut self) {
        for j in 0..self.dim() {
            for i in j + 1..self.dim() {
                self.p[(j, i)] = self.p[(i, j)];
            }
        }
    }
}

/// Each row `r` of three columns of length `n`, stored one after another in `columns`:
/// `(c0[r], c1[r], c2[r]) ← G (c0[r], c1[r], c2[r])`, G row-major 3 x 3.
fn transform_rows_3(columns: &mut [f64], n: usize, g: &[f64; 9]) {
    let (c0, rest) = columns.split_at_mut(n);
    let (c1, c2) = rest.split_at_mut(n);
    for ((a, b), c) in c0.iter_mut().zip(c1.iter_mut()).zip(c2[..n].iter_mut()) {
        let (x, y, z) = (*a, *b, *c);
        *a = g[0] * x + g[1] * y + g[2] * z;
        *b = g[3] * x + g[4] * y + g[5] * z;
        *c = g[6] * x + g[7] * y + g[8] * z;
    }
}

/// `x ← G x` for a short segment, G row-major d x d (d = x.len()).
#[inline]
pub(crate) fn transform_segment(x: &mut [f64], g: &[f64], buf: &mut [f64]) {
    if let (Ok(x3), Ok(g3)) = (<&mut [f64; 3]>::try_from(&mut *x), <&[f64; 9]>::try_from(g)) {
        // SO(3), the common case: unrolled.
        let [a, b, c] = *x3;
        *x3 = [g3[0] * a + g3[1] * b + g3[2] * c, g3[3] * a + g3[4] * b + g3[5] * c, g3[6] * a + g3[7] * b + g3[8] * c];
        return;
    }
    let d = x.len();
    for i in 0..d {
        buf[i] = (0..d).map(|j| g[i * d + j] * x[j]).sum();
    }
    x.copy_from_slice(&buf[..d]);
}

/// A block-diagonal transform that is the identity except on some blocks: per block its
/// first error-state index and dimension d, and its d x d matrix, row-major. Its buffers
/// are reused from one update's reset to the next.
#[derive(Clone, Debug, Default)]
pub(crate) struct BlockTransforms {
    blocks: Vec<(usize, usize)>,
    g: Vec<f64>,
    /// Scratch of the transform: a segment's product, one row of a block, a block's columns.
    buf: Vec<f64>,
    row: Vec<f64>,
    columns: Vec<f64>,
}

impl BlockTransforms {
    pub(crate) fn clear(&mut self) {
        self.blocks.clear();
        self.g.clear();
    }

    /// Appends a block of `d` dims at `start` and returns its matrix to fill (zeros).
    pub(crate) fn push(&mut self, start: usize, d: usize) -> &mut [f64] {
        self.blocks.push((start, d));
        let at = self.g.len();
        self.g.resize(at + d * d, 0.0);
        &mut self.g[at..]
    }

    /// Drops the block pushed last (its transform turned out to be the identity).
    pub(crate) fn pop(&mut self) {
        if let Some((_, d)) = self.blocks.pop() {
            self.g.truncate(self.g.len() - d * d);
        }
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.blocks.is_empty()
    }

    pub(crate) fn max_dof(&self) -> usize {
        self.blocks.iter().map(|b| b.1).max().unwrap_or(0)
    }

    /// `(start, d, G)` per block.
    pub(crate) fn iter(&self) -> impl Iterator<Item = (usize, usize, &[f64])> + '_ {
        let mut at = 0;
        self.blocks.iter().map(move |&(start, d)| {
            let g = &self.g[at..at + d * d];
            at += d * d;
            (start, d, g)
        })
    }
}
