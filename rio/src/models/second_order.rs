//! The second-order noise of a vector seen through an uncertain rotation (docs/rio-models.md,
//! "Second-order noise of an uncertain calibration").
//!
//! A radar-frame prediction `v_R = R_IRᵀ w`, with `R_IR ⊞ δθ = R_IR Exp(δθ)` and the other
//! blocks' first-order error `a` already rotated into the radar frame, is, to second order,
//!
//! ```text
//! Exp(−δθ) (v̂ + a) ≈ v̂ + a + [v̂]× δθ + a × δθ + ½ δθ × (δθ × v̂)
//! ```
//!
//! The EKF keeps the first-order terms. Each component of the last two is a quadratic form
//! `½ xᵀ Mᵢ x` of `x = (δθ, a) ~ N(0, C)`, whose covariance is `½ tr(Mᵢ C Mⱼ C)` (the
//! Gaussian second-order filter's term; Bar-Shalom, Li and Kirubarajan 2001, §10.3.2).
//! With the calibration known to a degree it is a millionth of the Doppler noise; with
//! it tens of degrees off, the Jacobian `[v̂]×` is as uncertain as the velocity it is
//! built from, and leaving this term out lets a slow scan turn the calibration by degrees.
//! The term's mean, `½ tr(Mᵢ C)`, is left out: a rotation keeps the length of `v̂`, which
//! that mean shortens.

use nalgebra::{Matrix3, Matrix6, Vector3};

/// `Mᵢ` of component `i`, in `x = (δθ, a)` order: the `a × δθ` term in the off-diagonal
/// blocks (`[k][j] = ε_ijk` for `θ_k a_j`), `½ δθ × (δθ × v̂)` in the `δθ` block.
fn quadratic_form(i: usize, v: &Vector3<f64>) -> Matrix6<f64> {
    let e = Vector3::ith(i, 1.0);
    let mut m = Matrix6::zeros();
    let rotation = 0.5 * (e * v.transpose() + v * e.transpose()) - Matrix3::identity() * v[i];
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&rotation);
    for j in 0..3 {
        for k in 0..3 {
            let eps = levi_civita(i, j, k);
            m[(k, 3 + j)] = eps;
            m[(3 + j, k)] = eps;
        }
    }
    m
}

fn levi_civita(i: usize, j: usize, k: usize) -> f64 {
    match (i, j, k) {
        (0, 1, 2) | (1, 2, 0) | (2, 0, 1) => 1.0,
        (0, 2, 1) | (2, 1, 0) | (1, 0, 2) => -1.0,
        _ => 0.0,
    }
}

/// The covariance of the second-order terms of `Exp(−δθ)(v + a)` for `(δθ, a) ~ N(0, joint)`
/// (`joint`: 6 x 6, `δθ` first; radar frame).
pub fn rotated_vector_covariance(v: &Vector3<f64>, joint: &Matrix6<f64>) -> Matrix3<f64> {
    let mc: Vec<Matrix6<f64>> = (0..3).map(|i| quadratic_form(i, v) * joint).collect();
    Matrix3::from_fn(|i, j| 0.5 * (mc[i] * mc[j]).trace())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The second-order remainder of `Exp(−θ)(v + a)`: the exact value less its first order.
    fn remainder(v: &Vector3<f64>, theta: &Vector3<f64>, a: &Vector3<f64>) -> Vector3<f64> {
        let rotated = eskf::so3::exp(&(-theta)) * (v + a);
        rotated - (v + a + v.cross(theta))
    }

    #[test]
    fn the_quadratic_forms_are_the_expansion() {
        let v = Vector3::new(0.4, -0.2, 0.9);
        let (theta, a) = (Vector3::new(0.3, -0.1, 0.2), Vector3::new(-0.05, 0.02, 0.04));
        let x = nalgebra::Vector6::new(theta.x, theta.y, theta.z, a.x, a.y, a.z);
        let expansion = a.cross(&theta) + 0.5 * theta.cross(&theta.cross(&v));
        for i in 0..3 {
            let form = 0.5 * (x.transpose() * quadratic_form(i, &v) * x)[(0, 0)];
            assert!((form - expansion[i]).abs() < 1e-15, "component {i}");
        }
    }

    /// Gaussian samples by Box-Muller from a fixed linear congruential sequence.
    fn normals(n: usize) -> Vec<f64> {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = || {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n).map(|_| (-2.0 * uniform().ln()).sqrt() * (2.0 * std::f64::consts::PI * uniform()).cos()).collect()
    }

    #[test]
    fn the_covariance_is_that_of_the_sampled_remainder() {
        // δθ about 6° per axis, correlated with a velocity error of about 3 cm/s.
        let l = Matrix6::from_fn(|i, j| {
            let scale = if i < 3 { 0.1 } else { 0.03 };
            match j {
                j if j > i => 0.0,
                j if j == i => scale,
                _ => 0.4 * scale,
            }
        });
        let joint = l * l.transpose();
        let v = Vector3::new(0.5, 0.1, -0.3);
        let z = normals(6 * 200_000);
        let samples: Vec<Vector3<f64>> = z
            .chunks(6)
            .map(|c| {
                let x = l * nalgebra::Vector6::from_column_slice(c);
                remainder(&v, &x.fixed_rows::<3>(0).into(), &x.fixed_rows::<3>(3).into())
            })
            .collect();
        let mean = samples.iter().sum::<Vector3<f64>>() / samples.len() as f64;
        let sampled = samples.iter().map(|s| (s - mean) * (s - mean).transpose()).sum::<Matrix3<f64>>()
            / (samples.len() - 1) as f64;
        let predicted = rotated_vector_covariance(&v, &joint);
        for i in 0..3 {
            let rel = (sampled[(i, i)] - predicted[(i, i)]).abs() / predicted[(i, i)];
            assert!(rel < 0.06, "axis {i}: sampled {} predicted {}", sampled[(i, i)], predicted[(i, i)]);
        }
    }
}
