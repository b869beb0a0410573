//! Propagation of a subset of blocks: `P_aa ← Φ P_aa Φᵀ + Q`, `P_ab ← Φ P_ab`.

use super::Covariance;
use crate::error::{FilterError, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

/// Cross terms not yet brought up to date: `P_ab` must still be multiplied by `phi`.
#[derive(Clone, Debug)]
pub(crate) struct Pending {
    /// Sorted error-state indices of the propagated set a.
    pub(crate) index: Vec<usize>,
    /// Product of the transitions since the last flush.
    phi: Mat<f64>,
    /// Scratch for the k x k products.
    tmp: Mat<f64>,
    /// Scratch for the gathered `P_aa` and for `Φ P_aa Φᵀ + Q`, reused across steps.
    paa: Mat<f64>,
    out: Mat<f64>,
}

impl Covariance {
    /// Propagates the blocks at `index` (sorted, distinct error-state indices) with
    /// transition `phi` and process noise `q` (both k x k, in the order of `index`).
    ///
    /// `P_aa` is updated now; `P_ab` for every other block b is deferred until
    /// [`flush`](Self::flush), which any operation reading it calls.
    pub fn propagate(&mut self, index: &[usize], phi: MatRef<'_, f64>, q: MatRef<'_, f64>) -> Result<()> {
        let k = index.len();
        if phi.nrows() != k || phi.ncols() != k || q.nrows() != k || q.ncols() != k {
            return Err(FilterError::dim(
                "transition and noise",
                format!("{k} x {k}"),
                format!("{} x {} and {} x {}", phi.nrows(), phi.ncols(), q.nrows(), q.ncols()),
            ));
        }
        if index.windows(2).any(|w| w[0] >= w[1]) || index.last().is_some_and(|&i| i >= self.dim()) {
            return Err(FilterError::dim("propagation index", "sorted distinct indices below n", format!("{index:?}")));
        }
        for j in 0..k {
            for i in 0..k {
                if !phi[(i, j)].is_finite() || !q[(i, j)].is_finite() {
                    return Err(FilterError::NonFinite(format!("transition or process noise at ({i}, {j})")));
                }
            }
        }
        if self.pending.as_ref().is_some_and(|p| p.index != index) {
            self.flush();
        }
        let n = self.dim();
        if self.pending.is_none() && k < n {
            self.pending = Some(Pending {
                index: index.to_vec(),
                phi: Mat::identity(k, k),
                tmp: Mat::zeros(k, k),
                paa: Mat::zeros(k, k),
                out: Mat::zeros(k, k),
            });
        }

        // P_aa ← Φ P_aa Φᵀ + Q on a gathered copy, in the pending set's buffers (no
        // allocation per step) or, when a is the whole state, in local ones.
        let Covariance { p: pm, pending } = self;
        let mut local = None;
        let (paa, tmp, out) = match pending {
            Some(s) => (&mut s.paa, &mut s.tmp, &mut s.out),
            None => {
                let (a, b, c) = local.insert((Mat::zeros(k, k), Mat::zeros(k, k), Mat::zeros(k, k)));
                (a, b, c)
            }
        };
        for j in 0..k {
            for i in 0..k {
                paa[(i, j)] = pm[(index[i], index[j])];
            }
        }
        matmul(tmp.as_mut(), Accum::Replace, phi, paa.as_ref(), 1.0, Par::Seq);
        out.copy_from(q);
        matmul(out.as_mut(), Accum::Add, tmp.as_ref(), phi.transpose(), 1.0, Par::Seq);
        for j in 0..k {
            for i in 0..k {
                // Average with the transpose so P_aa stays exactly symmetric.
                pm[(index[i], index[j])] = 0.5 * (out[(i, j)] + out[(j, i)]);
            }
        }

        // (When a is the whole state nothing is deferred.)
        if let Some(p) = pending {
            matmul(p.tmp.as_mut(), Accum::Replace, phi, p.phi.as_ref(), 1.0, Par::Seq);
            std::mem::swap(&mut p.phi, &mut p.tmp);
        }
        Ok(())
    }

    /// Applies deferred propagation to the cross terms: `P_ab ← Φ_acc P_ab`.
    pub fn flush(&mut self) {
        let Some(p) = self.pending.take() else { return };
        let n = self.dim();
        let k = p.index.len();
        let outside: Vec<usize> = {
            let mut inside = vec![false; n];
            for &i in &p.index {
                inside[i] = true;
            }
            (0..n).filter(|&i| !inside[i]).collect()
        };
        let pab = Mat::from_fn(k, outside.len(), |i, j| self.p[(p.index[i], outside[j])]);
        let mut out = Mat::<f64>::zeros(k, outside.len());
        matmul(out.as_mut(), Accum::Replace, p.phi.as_ref(), pab.as_ref(), 1.0, Par::Seq);
        for (j, &c) in outside.iter().enumerate() {
            for (i, &r) in p.index.iter().enumerate() {
                self.p[(r, c)] = out[(i, j)];
                self.p[(c, r)] = out[(i, j)];
            }
        }
    }

    /// True while some cross terms wait for a flush.
    pub fn has_pending(&self) -> bool {
        self.pending.is_some()
    }
}
