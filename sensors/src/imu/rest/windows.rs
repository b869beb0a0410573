//! Sub-window statistics of an IMU stream: per-window sums and within-window
//! scatter, accumulated so that any run of consecutive windows is summarised in O(1).

use crate::data::ImuSample;
use nalgebra::Vector3;
use std::ops::{Add, Sub};

/// Which sensor a statistic is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RestSensor {
    Accelerometer,
    Gyroscope,
}

/// Moments of one sensor over some samples: count, sum, and the sum of squared
/// deviations from each sub-window's own mean (so slow changes between windows do
/// not enter the scatter, vibration within a window does).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    pub n: f64,
    pub sum: Vector3<f64>,
    pub scatter: Vector3<f64>,
    /// Degrees of freedom of `scatter`: samples minus windows.
    pub dof: f64,
}

impl Moments {
    fn of_window(values: impl Iterator<Item = Vector3<f64>> + Clone) -> Self {
        let n = values.clone().count() as f64;
        let sum: Vector3<f64> = values.clone().sum();
        let mean = sum / n;
        let scatter = values.map(|v| (v - mean).component_mul(&(v - mean))).sum();
        Moments { n, sum, scatter, dof: n - 1.0 }
    }

    pub fn mean(&self) -> Vector3<f64> {
        self.sum / self.n
    }

    /// Per-axis variance of one sample, pooled over the windows, at least `floor`.
    pub fn sample_variance(&self, floor: f64) -> Vector3<f64> {
        let pooled = if self.dof > 0.0 { self.scatter / self.dof } else { Vector3::zeros() };
        pooled.map(|v| v.max(floor))
    }
}

impl Add for Moments {
    type Output = Moments;
    fn add(self, o: Moments) -> Moments {
        Moments { n: self.n + o.n, sum: self.sum + o.sum, scatter: self.scatter + o.scatter, dof: self.dof + o.dof }
    }
}

impl Sub for Moments {
    type Output = Moments;
    fn sub(self, o: Moments) -> Moments {
        Moments { n: self.n - o.n, sum: self.sum - o.sum, scatter: self.scatter - o.scatter, dof: self.dof - o.dof }
    }
}

/// Both sensors' moments over the same samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Span {
    pub accel: Moments,
    pub gyro: Moments,
}

impl Add for Span {
    type Output = Span;
    fn add(self, o: Span) -> Span {
        Span { accel: self.accel + o.accel, gyro: self.gyro + o.gyro }
    }
}

impl Sub for Span {
    type Output = Span;
    fn sub(self, o: Span) -> Span {
        Span { accel: self.accel - o.accel, gyro: self.gyro - o.gyro }
    }
}

/// The stream cut into consecutive windows of `len` samples (the last one holds
/// what is left, at least 2 samples, or joins the one before).
pub struct Windows {
    /// First sample of each window, then the sample count.
    bounds: Vec<usize>,
    /// Moments of windows `0..j` at index `j`.
    cumulative: Vec<Span>,
}

impl Windows {
    pub fn new(samples: &[ImuSample], len: usize) -> Self {
        let n = samples.len();
        let mut bounds: Vec<usize> = (0..n).step_by(len.max(2)).collect();
        if bounds.len() > 1 && n - bounds[bounds.len() - 1] < 2 {
            bounds.pop();
        }
        bounds.push(n);
        let mut cumulative = vec![Span::default()];
        for w in bounds.windows(2) {
            let s = &samples[w[0]..w[1]];
            let window = Span {
                accel: Moments::of_window(s.iter().map(|x| x.accel)),
                gyro: Moments::of_window(s.iter().map(|x| x.gyro)),
            };
            cumulative.push(cumulative[cumulative.len() - 1] + window);
        }
        Windows { bounds, cumulative }
    }

    pub fn count(&self) -> usize {
        self.bounds.len() - 1
    }

    /// The first sample of window `j` (`j == count()` gives the sample count).
    pub fn first_sample(&self, j: usize) -> usize {
        self.bounds[j]
    }

    /// Moments of windows `a..b`.
    pub fn span(&self, a: usize, b: usize) -> Span {
        self.cumulative[b] - self.cumulative[a]
    }
}
