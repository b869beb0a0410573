//! One-dimensional septic (degree 7) segments: the smallest polynomial that meets
//! position, velocity, acceleration and jerk at both ends, so that a chain of them
//! is continuous up to jerk and a flat-output drone's body rate stays continuous.

use nalgebra::{Matrix4, Vector4};

/// Value and derivatives of a scalar at a knot: [x, x', x'', x'''] (units per s^k).
pub type KnotState = [f64; 4];

/// x(t) = sum_k c_k tau^k with tau = (t - t0) / duration, tau in [0, 1].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SepticSegment {
    coeffs: [f64; 8],
    duration: f64,
}

const FACTORIAL: [f64; 4] = [1.0, 1.0, 2.0, 6.0];

/// k! / (k - m)!, the m-th derivative factor of tau^k at tau = 1.
fn falling(k: usize, m: usize) -> f64 {
    (0..m).map(|i| (k - i) as f64).product()
}

impl SepticSegment {
    /// The segment from `start` to `end` over `duration` seconds (must be > 0).
    pub fn new(start: KnotState, end: KnotState, duration: f64) -> Self {
        let mut coeffs = [0.0; 8];
        // In tau, the m-th derivative scales by duration^m.
        let scale = |m: usize| duration.powi(m as i32);
        for m in 0..4 {
            coeffs[m] = start[m] * scale(m) / FACTORIAL[m];
        }
        // Conditions at tau = 1 on the four unknown high coefficients.
        let a = Matrix4::from_fn(|m, j| falling(j + 4, m));
        let b = Vector4::from_fn(|m, _| {
            let known: f64 = (m..4).map(|k| coeffs[k] * falling(k, m)).sum();
            end[m] * scale(m) - known
        });
        // The matrix is constant and invertible (a Hermite interpolation system).
        let high = a.lu().solve(&b).unwrap_or_else(Vector4::zeros);
        coeffs[4..8].copy_from_slice(high.as_slice());
        SepticSegment { coeffs, duration }
    }

    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Derivatives 0..=4 at `s` seconds into the segment (clamped into it).
    pub fn eval(&self, s: f64) -> [f64; 5] {
        let tau = (s / self.duration).clamp(0.0, 1.0);
        let mut out = [0.0; 5];
        for (m, o) in out.iter_mut().enumerate() {
            // Horner on the m-th derivative's coefficients.
            let mut acc = 0.0;
            for k in (m..8).rev() {
                acc = acc * tau + self.coeffs[k] * falling(k, m);
            }
            *o = acc / self.duration.powi(m as i32);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meets_both_ends_and_derivatives_are_consistent() {
        let (start, end, dur) = ([0.3, -0.2, 0.5, 1.0], [1.7, 0.4, -0.3, 0.0], 1.3);
        let seg = SepticSegment::new(start, end, dur);
        let (e0, e1) = (seg.eval(0.0), seg.eval(dur));
        for m in 0..4 {
            assert!((e0[m] - start[m]).abs() < 1e-10, "start derivative {m}");
            assert!((e1[m] - end[m]).abs() < 1e-9, "end derivative {m}");
        }
        let h = 1e-6;
        for &s in &[0.2, 0.65, 1.1] {
            let (a, b, c) = (seg.eval(s - h), seg.eval(s), seg.eval(s + h));
            for m in 0..4 {
                let num = (c[m] - a[m]) / (2.0 * h);
                assert!((num - b[m + 1]).abs() < 1e-5 * (1.0 + b[m + 1].abs()), "derivative {} at {s}", m + 1);
            }
        }
    }
}
