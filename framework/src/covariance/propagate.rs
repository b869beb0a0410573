//! Propagation of a subset of blocks: `P_aa ← Φ P_aa Φᵀ + Q`, `P_ab ← Φ P_ab`.

use super::Covariance;
use crate::error::{FilterError, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use std::ops::Range;

/// Cross terms not yet brought up to date: `P_ab` must still be multiplied by `phi`.
/// Its buffers outlive a flush (Covariance::spare), so steady-state propagation and
/// flushing do not allocate.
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
    /// Scratch of the flush: the indices outside a, the gathered `P_ab` and `Φ P_ab`.
    outside: Vec<usize>,
    pab: Mat<f64>,
    product: Mat<f64>,
}

impl Pending {
    fn new() -> Self {
        let z = || Mat::zeros(0, 0);
        Pending {
            index: Vec::new(),
            phi: z(),
            tmp: z(),
            paa: z(),
            out: z(),
            outside: Vec::new(),
            pab: z(),
            product: z(),
        }
    }

    /// Starts deferring for the set `index`, reusing the buffers.
    fn start(mut self, index: &[usize]) -> Self {
        let k = index.len();
        self.index.clear();
        self.index.extend_from_slice(index);
        for m in [&mut self.tmp, &mut self.paa, &mut self.out] {
            m.resize_with(k, k, |_, _| 0.0);
        }
        self.phi.resize_with(k, k, |_, _| 0.0);
        self.phi.fill(0.0);
        self.phi.diagonal_mut().fill(1.0);
        self
    }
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
            self.pending = Some(self.spare.take().unwrap_or_else(Pending::new).start(index));
        }

        // P_aa ← Φ P_aa Φᵀ + Q on a gathered copy, in the pending set's buffers (no
        // allocation per step) or, when a is the whole state, in local ones.
        let Covariance { p: pm, pending, .. } = self;
        let mut local = None;
        let (paa, tmp, out) = match pending {
            Some(s) => (&mut s.paa, &mut s.tmp, &mut s.out),
            None => {
                let (a, b, c) = local.insert((Mat::zeros(k, k), Mat::zeros(k, k), Mat::zeros(k, k)));
                (a, b, c)
            }
        };
        // A contiguous set (an IMU's blocks, in order) is read and written as a view.
        let start = index.first().copied().unwrap_or(0);
        let contiguous = index.last().is_some_and(|&last| last + 1 - start == k);
        if contiguous {
            matmul(tmp.as_mut(), Accum::Replace, phi, pm.as_ref().submatrix(start, start, k, k), 1.0, Par::Seq);
        } else {
            for j in 0..k {
                for i in 0..k {
                    paa[(i, j)] = pm[(index[i], index[j])];
                }
            }
            matmul(tmp.as_mut(), Accum::Replace, phi, paa.as_ref(), 1.0, Par::Seq);
        }
        out.copy_from(q);
        matmul(out.as_mut(), Accum::Add, tmp.as_ref(), phi.transpose(), 1.0, Par::Seq);
        // Average with the transpose so P_aa stays exactly symmetric.
        let mut write = |i: usize, j: usize, v: f64| match contiguous {
            true => pm[(start + i, start + j)] = v,
            false => pm[(index[i], index[j])] = v,
        };
        for j in 0..k {
            for i in 0..k {
                write(i, j, 0.5 * (out[(i, j)] + out[(j, i)]));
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
        let Some(mut p) = self.pending.take() else { return };
        let n = self.dim();
        let k = p.index.len();
        p.outside.clear();
        let mut next = p.index.iter().copied().peekable();
        for i in 0..n {
            if next.next_if_eq(&i).is_none() {
                p.outside.push(i);
            }
        }
        let (index, outside) = (&p.index, &p.outside);
        p.pab.resize_with(k, outside.len(), |_, _| 0.0);
        for (j, &c) in outside.iter().enumerate() {
            for (i, &r) in index.iter().enumerate() {
                p.pab[(i, j)] = self.p[(r, c)];
            }
        }
        p.product.resize_with(k, outside.len(), |_, _| 0.0);
        matmul(p.product.as_mut(), Accum::Replace, p.phi.as_ref(), p.pab.as_ref(), 1.0, Par::Seq);
        for (j, &c) in outside.iter().enumerate() {
            for (i, &r) in index.iter().enumerate() {
                self.p[(r, c)] = p.product[(i, j)];
                self.p[(c, r)] = p.product[(i, j)];
            }
        }
        self.spare = Some(p);
    }

    /// Adds process noise `q` (d x d, finite, symmetric) to the contiguous block `range`,
    /// a block whose transition is the identity (a random walk). Unlike a propagation it
    /// leaves deferred cross terms deferred when the block lies wholly inside or wholly
    /// outside the propagated set: `Φ_acc` is unchanged by a noise that touches no
    /// `P_ab` entry.
    pub fn add_noise(&mut self, range: Range<usize>, q: MatRef<'_, f64>) -> Result<()> {
        let d = range.len();
        if q.nrows() != d || q.ncols() != d || range.end > self.dim() {
            return Err(FilterError::dim(
                "process noise",
                format!("{d} x {d} within {}", self.dim()),
                format!("{} x {}", q.nrows(), q.ncols()),
            ));
        }
        if let Some(p) = &self.pending {
            let inside = range.clone().filter(|i| p.index.binary_search(i).is_ok()).count();
            if inside != 0 && inside != d {
                self.flush();
            }
        }
        for (j, c) in range.clone().enumerate() {
            for (i, r) in range.clone().enumerate() {
                self.p[(r, c)] += 0.5 * (q[(i, j)] + q[(j, i)]);
            }
        }
        Ok(())
    }

    /// True while some cross terms wait for a flush.
    pub fn has_pending(&self) -> bool {
        self.pending.is_some()
    }
}
