//! Random draws for the simulator, on top of the platform-independent
//! [`GaussianRng`], and one independent stream per part of the simulation so
//! that, e.g., changing the radar settings leaves the IMU noise unchanged.

use sensors::trajectory::GaussianRng;

/// The parts of a simulation that draw random numbers, each from its own stream.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    World = 1,
    Flight = 2,
    Imu = 3,
    Radar = 4,
    /// A stream of its own, so that adding the barometer left the IMU and radar draws as they were.
    Baro = 5,
}

/// The seed of `stream` for the master `seed`: one SplitMix64 step of a mix of both,
/// so neighbouring seeds give unrelated streams.
pub fn stream_seed(seed: u64, stream: Stream) -> u64 {
    GaussianRng::new(seed ^ (stream as u64).wrapping_mul(0xD1B5_4A32_D192_ED03)).next_u64()
}

/// The seed of item `index` (e.g. one radar scan) of a stream, so that each item's
/// draws do not depend on how many earlier items drew.
pub fn item_seed(stream_seed: u64, index: u64) -> u64 {
    GaussianRng::new(stream_seed ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15)).next_u64()
}

/// Uniform, Gaussian and count draws.
#[derive(Clone, Debug)]
pub struct SimRng(GaussianRng);

impl SimRng {
    pub fn new(seed: u64) -> Self {
        SimRng(GaussianRng::new(seed))
    }

    /// Uniform in (0, 1].
    pub fn uniform(&mut self) -> f64 {
        self.0.uniform()
    }

    /// Uniform between `lo` and `hi`.
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.0.uniform()
    }

    pub fn normal(&mut self) -> f64 {
        self.0.normal()
    }

    /// True with probability `p`.
    pub fn chance(&mut self, p: f64) -> bool {
        // uniform() is in (0, 1]: p = 0 never fires, p = 1 always does.
        self.0.uniform() <= p
    }

    /// An integer with expectation `x` (x >= 0): floor(x), plus one with the fractional part's probability.
    pub fn round_stochastic(&mut self, x: f64) -> usize {
        let x = x.max(0.0);
        let base = x.floor();
        base as usize + usize::from(self.chance(x - base))
    }

    /// A seed for a sub-generator.
    pub fn next_seed(&mut self) -> u64 {
        self.0.next_u64()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_and_counts_have_the_right_mean() {
        let s: Vec<u64> = [Stream::World, Stream::Flight, Stream::Imu, Stream::Radar, Stream::Baro]
            .iter()
            .map(|&k| stream_seed(1, k))
            .collect();
        for i in 0..s.len() {
            for j in 0..i {
                assert_ne!(s[i], s[j]);
            }
        }
        let mut rng = SimRng::new(3);
        let n = 20_000;
        let total: usize = (0..n).map(|_| rng.round_stochastic(2.3)).sum();
        assert!((total as f64 / n as f64 - 2.3).abs() < 0.02);
        assert!(!rng.chance(0.0) && rng.chance(1.0));
    }
}
