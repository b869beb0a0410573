//! Mean and spread of one metric over the runs.

use serde::Serialize;

/// Mean, sample standard deviation (n − 1 in the denominator), min, max and median.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Values summarised (runs where the metric exists).
    pub n: usize,
    pub mean: f64,
    /// Sample standard deviation `sqrt(Σ(x − mean)² / (n − 1))`; 0 for a single value.
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Middle value, or the mean of the two middle values for an even count.
    pub median: f64,
}

impl Summary {
    /// The summary of the finite values in `values`; `None` if there are none.
    pub fn of(values: &[f64]) -> Option<Summary> {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let std = if n > 1 { (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt() } else { 0.0 };
        let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
        Some(Summary { n, mean, std, min: v[0], max: v[n - 1], median })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_summary() {
        let s = Summary::of(&[4.0, 1.0, 3.0, 2.0, f64::NAN]).unwrap();
        assert_eq!((s.n, s.mean, s.min, s.max, s.median), (4, 2.5, 1.0, 4.0, 2.5));
        assert!((s.std - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        let one = Summary::of(&[7.0]).unwrap();
        assert_eq!((one.std, one.median), (0.0, 7.0));
        assert!(Summary::of(&[]).is_none());
    }
}
