//! A small deterministic Gaussian generator for synthetic data.
//!
//! SplitMix64 (Steele, Lea, Flood 2014; the seeder of xoshiro) for uniform
//! 64-bit words, Box-Muller for normals. Written out rather than taken from
//! `rand` so that a seed gives the same data on every platform and every
//! dependency version: the simulator's datasets must be reproducible.

/// Deterministic standard-normal generator.
#[derive(Clone, Debug)]
pub struct GaussianRng {
    state: u64,
    spare: Option<f64>,
}

impl GaussianRng {
    pub fn new(seed: u64) -> Self {
        GaussianRng { state: seed, spare: None }
    }

    /// Next uniform 64-bit word (SplitMix64).
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in (0, 1], 53 random bits: never 0, so `ln` below is finite.
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
    }

    /// A standard normal sample (Box-Muller, both outputs used).
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        let r = (-2.0 * self.uniform().ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * self.uniform()).sin_cos();
        self.spare = Some(r * s);
        r * c
    }

    /// A vector of three independent normals of standard deviation `sigma`.
    pub fn normal3(&mut self, sigma: f64) -> nalgebra::Vector3<f64> {
        nalgebra::Vector3::new(self.normal(), self.normal(), self.normal()) * sigma
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_moments_and_determinism() {
        let mut a = GaussianRng::new(7);
        let n = 200_000;
        let (mut m1, mut m2) = (0.0, 0.0);
        for _ in 0..n {
            let z = a.normal();
            m1 += z;
            m2 += z * z;
        }
        m1 /= n as f64;
        m2 /= n as f64;
        assert!(m1.abs() < 0.01, "mean {m1}");
        assert!((m2 - 1.0).abs() < 0.015, "variance {m2}");
        let (mut b, mut c) = (GaussianRng::new(42), GaussianRng::new(42));
        for _ in 0..10 {
            assert_eq!(b.normal().to_bits(), c.normal().to_bits());
        }
    }
}
