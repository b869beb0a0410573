//! The barometer's samples averaged over short windows (`[barometer] window_s`), and its
//! white noise learnt from them.
//!
//! A 50 Hz barometer's samples are not 50 independent heights a second: what does not
//! average away (prop wash, draughts, the sensor's own 1/f noise) is shared between
//! neighbours. The stage therefore fuses one mean per window, with the variance
//! `σ_w² / n + σ_c²`: the white part `σ_w` (learnt) averaged over the `n` samples, and the
//! shared part `σ_c` (`correlated_sigma_m`) not. The mean's time is the mean of the
//! samples' times, `lag` before the window's last sample (model.rs compensates it).
//!
//! `σ_w` comes from the data, as the Doppler stage's noise does: from first differences,
//! `h_k − h_{k−1}`, whose spread is `√2 σ_w` when the noise is white and the vehicle's
//! own height change between samples (centimetres) is small against it. The median
//! absolute difference (×1.4826/√2) ignores the few differences a gust or a step makes.

use std::collections::VecDeque;

/// The learnt white noise looks back this many differences (2 s at 50 Hz).
const NOISE_HISTORY: usize = 100;
/// Fewest differences the learnt noise is trusted from.
const NOISE_MIN_SAMPLES: usize = 10;

/// One window's mean height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowMean {
    pub height: f64,
    /// How long before the window's last sample the mean applies, s.
    pub lag_s: f64,
    pub samples: usize,
}

/// Collects samples into windows and learns the white noise.
#[derive(Clone, Debug, Default)]
pub struct HeightWindows {
    /// (time, height) of the current window's samples.
    current: Vec<(f64, f64)>,
    last_height: Option<f64>,
    differences: VecDeque<f64>,
}

impl HeightWindows {
    /// Adds a sample at `t` (s); returns the window's mean when `t` closes a window of
    /// `window_s`.
    pub fn push(&mut self, t: f64, height: f64, window_s: f64) -> Option<WindowMean> {
        if let Some(last) = self.last_height.replace(height) {
            self.differences.push_back(height - last);
            if self.differences.len() > NOISE_HISTORY {
                self.differences.pop_front();
            }
        }
        self.current.push((t, height));
        let start = self.current[0].0;
        if t - start + 1e-9 < window_s && window_s > 0.0 {
            return None;
        }
        let n = self.current.len() as f64;
        let (t_mean, h_mean) = self.current.iter().fold((0.0, 0.0), |(a, b), (t, h)| (a + t / n, b + h / n));
        let mean = WindowMean { height: h_mean, lag_s: t - t_mean, samples: self.current.len() };
        self.current.clear();
        Some(mean)
    }

    /// The white noise σ learnt from the recent differences, m (`None` until enough).
    pub fn white_sigma(&self) -> Option<f64> {
        if self.differences.len() < NOISE_MIN_SAMPLES {
            return None;
        }
        let mut abs: Vec<f64> = self.differences.iter().map(|d| d.abs()).collect();
        abs.sort_by(f64::total_cmp);
        let median = abs[abs.len() / 2];
        Some(1.4826 * median / std::f64::consts::SQRT_2)
    }

    /// Forgets the current window (after a re-anchoring).
    pub fn restart(&mut self) {
        self.current.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensors::trajectory::GaussianRng;

    #[test]
    fn windows_average_and_say_their_lag() {
        let mut w = HeightWindows::default();
        // 50 Hz, 0.2 s windows: ten samples each, the mean 0.09 s before the last.
        let means: Vec<WindowMean> = (0..30).filter_map(|k| w.push(k as f64 * 0.02, k as f64, 0.18)).collect();
        assert_eq!(means.len(), 3);
        assert_eq!(means[0].samples, 10);
        assert!((means[0].height - 4.5).abs() < 1e-12);
        assert!((means[0].lag_s - 0.09).abs() < 1e-12);
    }

    #[test]
    fn the_learnt_noise_is_the_white_noise_and_ignores_steps() {
        let mut rng = GaussianRng::new(7);
        let mut w = HeightWindows::default();
        for k in 0..200 {
            let step = if k >= 150 { 5.0 } else { 0.0 };
            w.push(k as f64 * 0.02, 0.001 * k as f64 + step + 0.4 * rng.normal(), 0.2);
        }
        let sigma = w.white_sigma().unwrap();
        assert!((0.3..0.5).contains(&sigma), "{sigma}");
    }
}
