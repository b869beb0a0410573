//! Dense reference implementations of the covariance operations, written the
//! textbook way with full-size matrices (nalgebra), independent of the
//! sparse-aware code in the library. Used by tests and benchmarks only.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};

/// Full n x n Φ that is `phi` on `index` and the identity elsewhere; Q likewise.
pub fn embed(n: usize, index: &[usize], phi: &DMatrix<f64>, q: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut big_phi = DMatrix::identity(n, n);
    let mut big_q = DMatrix::zeros(n, n);
    for (a, &i) in index.iter().enumerate() {
        for (b, &j) in index.iter().enumerate() {
            big_phi[(i, j)] = phi[(a, b)];
            big_q[(i, j)] = q[(a, b)];
        }
    }
    (big_phi, big_q)
}

/// `Φ P Φᵀ + Q` with full matrices.
pub fn propagate(p: &DMatrix<f64>, phi: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    phi * p * phi.transpose() + q
}

/// The textbook EKF update with a full-width H: returns (P⁺ in Joseph form, δx).
pub fn update(
    p: &DMatrix<f64>,
    h: &DMatrix<f64>,
    r: &DVector<f64>,
    noise: &DMatrix<f64>,
) -> (DMatrix<f64>, DVector<f64>) {
    let n = p.nrows();
    let s = h * p * h.transpose() + noise;
    let chol = s.clone().cholesky().expect("S positive definite");
    // K = P Hᵀ S⁻¹  <=>  Kᵀ = S⁻¹ H P
    let k = chol.solve(&(h * p)).transpose();
    let dx = &k * r;
    let a = DMatrix::identity(n, n) - &k * h;
    let p_new = &a * p * a.transpose() + &k * noise * k.transpose();
    (p_new, dx)
}

/// Full H (m x n) from a compact one over `index`.
pub fn widen(n: usize, index: &[usize], h: &DMatrix<f64>) -> DMatrix<f64> {
    let mut big = DMatrix::zeros(h.nrows(), n);
    for (c, &j) in index.iter().enumerate() {
        big.set_column(j, &h.column(c));
    }
    big
}

/// Appends `δy = J δx + w`: `[[P, P Jᵀ], [J P, J P Jᵀ + N]]` with a full-width J (d x n).
pub fn augment(p: &DMatrix<f64>, j: &DMatrix<f64>, noise: &DMatrix<f64>) -> DMatrix<f64> {
    let n = p.nrows();
    let d = j.nrows();
    let mut out = DMatrix::zeros(n + d, n + d);
    out.view_mut((0, 0), (n, n)).copy_from(p);
    let jp = j * p;
    out.view_mut((n, 0), (d, n)).copy_from(&jp);
    out.view_mut((0, n), (n, d)).copy_from(&jp.transpose());
    out.view_mut((n, n), (d, d)).copy_from(&(&jp * j.transpose() + noise));
    out
}

/// Deletes rows and columns `start..start + d`.
pub fn marginalize(p: &DMatrix<f64>, start: usize, d: usize) -> DMatrix<f64> {
    p.clone().remove_rows(start, d).remove_columns(start, d)
}

/// Converts the library's faer covariance to nalgebra.
pub fn to_nalgebra(m: faer::MatRef<'_, f64>) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)])
}

pub fn max_abs_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).abs().max()
}
