//! The constraint on a measurement Jacobian: the least-squares closest `H*` with
//! `H* N_S = 0`,
//!
//! ```text
//! H* = H − H N_S (N_Sᵀ N_S)⁺ N_Sᵀ = H − (H U) Uᵀ
//! ```
//!
//! where S are the measured columns, N_S those rows of N, and U (|S| x r) an
//! orthonormal basis of the span of N_S: `N_S (N_Sᵀ N_S)⁺ N_Sᵀ` is the orthogonal
//! projector onto that span, whatever the rank of N_S. U comes from Gram-Schmidt
//! with re-orthogonalisation and a rank tolerance ([`RANK_TOLERANCE`]), which is
//! better conditioned than forming `N_Sᵀ N_S` and costs O(|S| k²); the
//! projection costs O(m |S| r).

use super::{UnobservableDirections, RANK_TOLERANCE};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};

/// Buffers reused across updates and propagation steps.
#[derive(Clone, Debug)]
pub(super) struct Scratch {
    /// N_S column-major, orthonormalised in place into U (its first r columns).
    basis: Vec<f64>,
    /// H U (m x r).
    hu: Mat<f64>,
    /// Propagation: the gathered rows and Φ times them.
    pub(super) gathered: Mat<f64>,
    pub(super) product: Mat<f64>,
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch { basis: Vec::new(), hu: Mat::zeros(0, 0), gathered: Mat::zeros(0, 0), product: Mat::zeros(0, 0) }
    }
}

impl UnobservableDirections {
    /// Replaces the compact Jacobian `h` (m x |S|, column c is error-state dimension
    /// `index[c]`) by the closest `H*` with `H* N[index, :] = 0`. Leaves `h`
    /// untouched (bit for bit) when `N[index, :]` is zero.
    pub(crate) fn constrain(&mut self, index: &[usize], mut h: MatMut<'_, f64>) {
        let rank = self.basis_of_measured_rows(index);
        if rank == 0 {
            return;
        }
        let Scratch { basis, hu, .. } = &mut self.scratch;
        let u = MatRef::from_column_major_slice(&basis[..rank * index.len()], index.len(), rank);
        hu.resize_with(h.nrows(), rank, |_, _| 0.0);
        matmul(hu.as_mut(), Accum::Replace, h.as_ref(), u, 1.0, Par::Seq);
        matmul(h.as_mut(), Accum::Add, hu.as_ref(), u.transpose(), -1.0, Par::Seq);
    }

    /// Orthonormalises `N[index, :]` into the first r columns of `scratch.basis`
    /// (column-major, |S| rows) and returns r, the numerical rank.
    fn basis_of_measured_rows(&mut self, index: &[usize]) -> usize {
        let (s, k) = (index.len(), self.directions());
        let basis = &mut self.scratch.basis;
        basis.clear();
        for c in 0..k {
            basis.extend(index.iter().map(|&i| self.n[(i, c)]));
        }
        let largest = basis.chunks_exact(s.max(1)).map(norm).fold(0.0, f64::max);
        let floor = RANK_TOLERANCE * largest;
        let mut rank = 0;
        for c in 0..k {
            let (done, rest) = basis.split_at_mut(c * s);
            let v = &mut rest[..s];
            // Twice is enough (Giraud et al. 2005): the second pass removes what
            // rounding left of the first.
            for _ in 0..2 {
                for u in done[..rank * s].chunks_exact(s) {
                    let dot: f64 = u.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
                    v.iter_mut().zip(u).for_each(|(x, a)| *x -= dot * a);
                }
            }
            let len = norm(v);
            if len > floor && len > 0.0 {
                v.iter_mut().for_each(|x| *x /= len);
                basis.copy_within(c * s..(c + 1) * s, rank * s);
                rank += 1;
            }
        }
        rank
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::super::UnobservableDirections;
    use faer::Mat;

    fn directions(rows: &[[f64; 2]]) -> UnobservableDirections {
        let mut u = UnobservableDirections::zeros(rows.len(), 2);
        u.set_rows(0, |r, c| rows[r][c], rows.len());
        u
    }

    fn h_times_n(h: &Mat<f64>, u: &UnobservableDirections, index: &[usize]) -> f64 {
        let mut worst = 0.0f64;
        for c in 0..u.directions() {
            for r in 0..h.nrows() {
                let v: f64 = index.iter().enumerate().map(|(j, &i)| h[(r, j)] * u.matrix()[(i, c)]).sum();
                worst = worst.max(v.abs());
            }
        }
        worst
    }

    #[test]
    fn the_projected_jacobian_annihilates_n_and_is_the_closest() {
        let mut u = directions(&[[1.0, 0.3], [0.0, 2.0], [0.5, -1.0], [4.0, 4.0]]);
        let h0 = Mat::from_fn(3, 3, |r, c| (r * 3 + c) as f64 * 0.7 - 2.0);
        let mut h = h0.clone();
        let index = [0, 2, 3];
        u.constrain(&index, h.as_mut());
        assert!(h_times_n(&h, &u, &index) < 1e-12);
        assert!(h_times_n(&h0, &u, &index) > 0.1);
        // Closest: the removed part H − H* lies in the span of N_S, so (H − H*) H*ᵀ = 0.
        for a in 0..3 {
            for b in 0..3 {
                let v: f64 = (0..3).map(|c| (h0[(a, c)] - h[(a, c)]) * h[(b, c)]).sum();
                assert!(v.abs() < 1e-10, "{v}");
            }
        }
        // Projecting again changes nothing.
        let once = h.clone();
        u.constrain(&index, h.as_mut());
        assert!((0..3).all(|r| (0..3).all(|c| (h[(r, c)] - once[(r, c)]).abs() < 1e-12)));
    }

    #[test]
    fn a_rank_deficient_or_zero_n_s_is_handled() {
        // The two directions are parallel on the measured rows: rank 1.
        let mut u = directions(&[[1.0, 2.0], [1.0, 2.0], [0.0, 7.0]]);
        let mut h = Mat::from_fn(2, 2, |r, c| [[1.0, 0.0], [0.5, 3.0]][r][c]);
        u.constrain(&[0, 1], h.as_mut());
        assert!(h_times_n(&h, &u, &[0, 1]) < 1e-12);
        assert!((h[(0, 0)] - 0.5).abs() < 1e-12 && (h[(1, 0)] + 1.25).abs() < 1e-12);
        // N_S = 0: H is kept bit for bit.
        let mut u = directions(&[[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]]);
        let h0 = Mat::from_fn(2, 2, |r, c| 0.1 + (r + c) as f64 / 3.0);
        let mut h = h0.clone();
        u.constrain(&[0, 1], h.as_mut());
        assert!((0..2).all(|r| (0..2).all(|c| h[(r, c)].to_bits() == h0[(r, c)].to_bits())));
    }
}
