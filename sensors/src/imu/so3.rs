//! SO(3) helpers used by the strapdown integration and its Jacobians.
//!
//! Written here rather than taken from nalgebra because the Jacobian tests
//! difference rotations of 1e-6 rad: `UnitQuaternion::angle` uses `acos(w)`,
//! which loses about half the digits there, while `atan2` below does not.
//! Convention: right (local) perturbation, R = R_hat * Exp(dtheta).

use nalgebra::{Matrix3, Quaternion, UnitQuaternion, Vector3};

/// Below this angle (rad) the closed forms are replaced by their Taylor series,
/// whose truncation error there is below 1e-16.
const SMALL_ANGLE: f64 = 1e-3;

/// [v]x: the skew-symmetric matrix with [v]x u = v x u.
#[inline]
pub fn hat(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Exp: rotation vector (rad) to unit quaternion, accurate at any angle.
#[inline]
pub fn exp(theta: &Vector3<f64>) -> UnitQuaternion<f64> {
    let phi2 = theta.norm_squared();
    let phi = phi2.sqrt();
    // sin(phi/2)/phi, by series near zero.
    let (c, s) = if phi < SMALL_ANGLE {
        (1.0 - phi2 / 8.0 + phi2 * phi2 / 384.0, 0.5 - phi2 / 48.0 + phi2 * phi2 / 3840.0)
    } else {
        let (sh, ch) = (0.5 * phi).sin_cos();
        (ch, sh / phi)
    };
    UnitQuaternion::new_normalize(Quaternion::new(c, s * theta.x, s * theta.y, s * theta.z))
}

/// Log: unit quaternion to rotation vector (rad) with angle in [0, pi].
#[inline]
pub fn log(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    let q = q.quaternion();
    // q and -q are the same rotation: pick w >= 0 so the angle is at most pi.
    let (w, v) = if q.w < 0.0 { (-q.w, -q.imag()) } else { (q.w, q.imag()) };
    let n = v.norm();
    if n < 1e-12 {
        // atan2(n, w) / n -> 1 / w, and w ~ 1 here.
        return v * (2.0 / w);
    }
    v * (2.0 * n.atan2(w) / n)
}

/// The SO(3) right Jacobian: Exp(theta + d) ~= Exp(theta) Exp(Jr(theta) d).
///
/// Jr(theta) = I - (1 - cos phi)/phi^2 [theta]x + (phi - sin phi)/phi^3 [theta]x^2.
#[inline]
pub fn right_jacobian(theta: &Vector3<f64>) -> Matrix3<f64> {
    let phi2 = theta.norm_squared();
    let phi = phi2.sqrt();
    let (a, b) = if phi < SMALL_ANGLE {
        (0.5 - phi2 / 24.0 + phi2 * phi2 / 720.0, 1.0 / 6.0 - phi2 / 120.0 + phi2 * phi2 / 5040.0)
    } else {
        let (s, c) = phi.sin_cos();
        ((1.0 - c) / phi2, (phi - s) / (phi2 * phi))
    };
    let k = hat(theta);
    Matrix3::identity() - k * a + k * k * b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip_small_and_large() {
        for theta in [
            Vector3::new(1e-9, -2e-9, 3e-9),
            Vector3::new(4e-4, 1e-4, -3e-4),
            Vector3::new(0.3, -0.2, 0.1),
            Vector3::new(2.0, 1.0, -1.5),
        ] {
            let back = log(&exp(&theta));
            assert!((back - theta).norm() <= 1e-15 + 1e-13 * theta.norm(), "{theta:?} -> {back:?}");
        }
    }

    #[test]
    fn right_jacobian_matches_definition() {
        for theta in [Vector3::new(1e-5, 2e-5, -1e-5), Vector3::new(0.7, -1.1, 0.4)] {
            let jr = right_jacobian(&theta);
            let h = 1e-6;
            for i in 0..3 {
                let d = Vector3::ith(i, h);
                // Log(Exp(theta)^-1 Exp(theta +- d)) / 2h, column i of Jr.
                let plus = log(&(exp(&theta).inverse() * exp(&(theta + d))));
                let minus = log(&(exp(&theta).inverse() * exp(&(theta - d))));
                let col = (plus - minus) / (2.0 * h);
                assert!((col - jr.column(i)).norm() < 1e-8, "{col:?} vs {:?}", jr.column(i));
            }
        }
    }
}
