//! SO(3) as Hamilton unit quaternions, with right (local) perturbations.
//!
//! `R ⊞ δθ = R · Exp(δθ)`. The functions here are the only place the
//! exponential, logarithm and their Jacobians are written; every model uses them.
//!
//! Jacobians follow Solà, Deray and Atchuthan, "A micro Lie theory for state
//! estimation in robotics" (2018): `Exp(θ + δ) ≈ Exp(θ) · Exp(Jr(θ) δ)` and
//! `Log(Exp(θ) · Exp(δ)) ≈ θ + Jr⁻¹(θ) δ`.

use super::Manifold;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Below this angle (rad) the closed forms switch to Taylor series.
const SMALL_ANGLE: f64 = 1e-5;

/// The skew-symmetric matrix `[v]×` with `[v]× w = v × w`.
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// The exponential map: the unit quaternion of the rotation by `|θ|` about `θ/|θ|`.
pub fn exp(theta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let angle2 = theta.norm_squared();
    let angle = angle2.sqrt();
    let (w, s) = if angle < SMALL_ANGLE {
        // cos(a/2) and sin(a/2)/a to fourth order.
        (1.0 - angle2 / 8.0 + angle2 * angle2 / 384.0, 0.5 - angle2 / 48.0)
    } else {
        let half = 0.5 * angle;
        (half.cos(), half.sin() / angle)
    };
    UnitQuaternion::new_unchecked(Quaternion::new(w, s * theta.x, s * theta.y, s * theta.z))
}

/// The logarithm map: the rotation vector of `q`, with angle in [0, π].
pub fn log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    // q and -q are the same rotation; take the one with w >= 0 so |θ| <= π.
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let sin_half = v.norm();
    if sin_half < SMALL_ANGLE {
        // θ = 2 atan2(s, w) v / s ≈ (2/w)(1 − s²/(3w²)) v
        let scale = 2.0 / w * (1.0 - sin_half * sin_half / (3.0 * w * w));
        v * scale
    } else {
        let angle = 2.0 * sin_half.atan2(w);
        v * (angle / sin_half)
    }
}

/// Right Jacobian Jr(θ) of SO(3).
pub fn right_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let a2 = theta.norm_squared();
    let a = a2.sqrt();
    let k = hat(theta);
    let (c1, c2) = if a < SMALL_ANGLE {
        (0.5 - a2 / 24.0, 1.0 / 6.0 - a2 / 120.0)
    } else {
        ((1.0 - a.cos()) / a2, (a - a.sin()) / (a2 * a))
    };
    Matrix3::identity() - k * c1 + k * k * c2
}

/// Inverse of the right Jacobian, Jr⁻¹(θ).
pub fn right_jacobian_inv(theta: &Vector3<f64>) -> Matrix3<f64> {
    let a2 = theta.norm_squared();
    let a = a2.sqrt();
    let k = hat(theta);
    let c = if a < SMALL_ANGLE { 1.0 / 12.0 + a2 / 720.0 } else { 1.0 / a2 - (1.0 + a.cos()) / (2.0 * a * a.sin()) };
    Matrix3::identity() + k * 0.5 + k * k * c
}

/// Left Jacobian Jl(θ) = Jr(−θ).
pub fn left_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    right_jacobian(&-theta)
}

impl Manifold for UnitQuaternion<f64> {
    const DOF: usize = 3;

    fn boxplus(&self, delta: &[f64]) -> Self {
        let d = exp(&Vector3::new(delta[0], delta[1], delta[2]));
        // Renormalise: repeated products drift off the unit sphere by rounding.
        UnitQuaternion::new_normalize(self.into_inner() * d.into_inner())
    }

    fn boxminus(&self, other: &Self, out: &mut [f64]) {
        let d = log(&(other.inverse() * self));
        out.copy_from_slice(d.as_slice());
    }

    /// After injecting δθ, the new error is δθ' ≈ δθ − δθ̂ − ½ δθ̂ × δθ, so
    /// G = I − ½[δθ̂]× (Solà, "Quaternion kinematics for the error-state Kalman
    /// filter", 2017, eq. 287, for the local error).
    fn reset_jacobian(delta: &[f64], out: &mut [f64]) -> bool {
        let g = Matrix3::identity() - hat(&Vector3::new(delta[0], delta[1], delta[2])) * 0.5;
        for r in 0..3 {
            for c in 0..3 {
                out[3 * r + c] = g[(r, c)];
            }
        }
        true
    }

    fn is_valid(&self) -> bool {
        let q = self.quaternion();
        q.coords.iter().all(|v| v.is_finite()) && (q.norm() - 1.0).abs() < 1e-6
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn exp_log_round_trip_across_angles() {
        for &a in &[0.0, 1e-12, 1e-7, 1e-5, 1e-3, 0.5, 1.0, 3.0, std::f64::consts::PI - 1e-6] {
            let v = Vector3::new(0.3, -0.5, 0.8).normalize() * a;
            assert_relative_eq!(log(&exp(&v)), v, epsilon = 1e-12);
        }
    }

    #[test]
    fn exp_matches_nalgebra() {
        let v = Vector3::new(0.3, -1.2, 0.4);
        let q = exp(&v);
        let r = UnitQuaternion::from_scaled_axis(v);
        assert_relative_eq!(q.into_inner().coords, r.into_inner().coords, epsilon = 1e-14);
    }

    #[test]
    fn right_jacobian_and_inverse_are_inverses() {
        for &a in &[0.0, 1e-6, 0.1, 1.0, 2.5] {
            let v = Vector3::new(-0.2, 0.7, 0.4).normalize() * a;
            let p = right_jacobian(&v) * right_jacobian_inv(&v);
            assert_relative_eq!(p, Matrix3::identity(), epsilon = 1e-10);
        }
    }

    #[test]
    fn right_jacobian_first_order_property() {
        // Exp(θ + δ) ≈ Exp(θ) Exp(Jr(θ) δ)
        let th = Vector3::new(0.4, -0.9, 1.3);
        let d = Vector3::new(1e-6, -2e-6, 0.5e-6);
        let lhs = exp(&(th + d));
        let rhs = exp(&th) * exp(&(right_jacobian(&th) * d));
        assert!(lhs.angle_to(&rhs) < 1e-11);
    }
}
