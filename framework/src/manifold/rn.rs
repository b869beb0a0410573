//! R^n blocks: nalgebra fixed-size vectors and plain `f64`.

use super::Manifold;
use nalgebra::SVector;

impl<const N: usize> Manifold for SVector<f64, N> {
    const DOF: usize = N;

    fn boxplus(&self, delta: &[f64]) -> Self {
        debug_assert_eq!(delta.len(), N);
        let mut out = *self;
        for (o, d) in out.iter_mut().zip(delta) {
            *o += d;
        }
        out
    }

    fn boxminus(&self, other: &Self, out: &mut [f64]) {
        for ((o, a), b) in out.iter_mut().zip(self.iter()).zip(other.iter()) {
            *o = a - b;
        }
    }

    fn is_valid(&self) -> bool {
        self.iter().all(|v| v.is_finite())
    }
}

impl Manifold for f64 {
    const DOF: usize = 1;

    fn boxplus(&self, delta: &[f64]) -> Self {
        self + delta[0]
    }

    fn boxminus(&self, other: &Self, out: &mut [f64]) {
        out[0] = self - other;
    }

    fn is_valid(&self) -> bool {
        self.is_finite()
    }
}
