//! The Monte Carlo NEES consistency test (Bar-Shalom, Li, Kirubarajan 2001, §5.4.2).
//!
//! For M runs, the average position NEES at time k, `ε̄_k = (1/M) Σ_i ε_i,k`, times M is
//! χ²-distributed with 3M degrees of freedom when the filter is consistent. The two-sided
//! 95 % bounds of `ε̄_k` are `[q(0.025, 3M)/M, q(0.975, 3M)/M]`; about 95 % of the time steps
//! of a consistent filter fall inside. Only time stamps present in every run are averaged.

use serde::Serialize;
use std::collections::BTreeMap;

/// Degrees of freedom of one position NEES sample.
pub const POSITION_DOF: usize = 3;

/// The average NEES over the runs at their common time stamps, and the bounds.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Consistency {
    /// Runs averaged (M).
    pub runs: usize,
    /// Two-sided bounds of the average NEES: `[q(α/2, 3M)/M, q(1 − α/2, 3M)/M]`.
    pub bounds: [f64; 2],
    pub confidence: f64,
    /// Share (0..1) of the common time steps whose average NEES is inside `bounds`.
    pub in_bounds: f64,
    /// Mean over time of the average NEES (≈ 3 when consistent).
    pub mean: f64,
    /// Common time steps.
    pub steps: usize,
    /// (time stamp in s, average NEES) per common step; not in montecarlo.json (see the CSV).
    #[serde(skip)]
    pub series: Vec<(f64, f64)>,
}

/// Two-sided bounds at `confidence` of the average of `runs` χ²(`dof`) samples.
pub fn average_nees_bounds(confidence: f64, dof: usize, runs: usize) -> [f64; 2] {
    let tail = (1.0 - confidence) / 2.0;
    let m = runs.max(1);
    let q = |p| eskf::chi2::quantile(p, dof * m) / m as f64;
    [q(tail), q(1.0 - tail)]
}

/// The consistency test over `runs`, each a time series of (time in ns, position NEES).
/// `None` without runs or without a time stamp common to all of them.
pub fn consistency(runs: &[&[(i64, f64)]], confidence: f64) -> Option<Consistency> {
    if runs.is_empty() {
        return None;
    }
    let mut sums: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    for run in runs {
        for &(t, e) in run.iter() {
            let s = sums.entry(t).or_insert((0.0, 0));
            s.0 += e;
            s.1 += 1;
        }
    }
    let m = runs.len();
    let series: Vec<(f64, f64)> =
        sums.into_iter().filter(|(_, (_, c))| *c == m).map(|(t, (s, _))| (t as f64 * 1e-9, s / m as f64)).collect();
    if series.is_empty() {
        return None;
    }
    let bounds = average_nees_bounds(confidence, POSITION_DOF, m);
    let inside = series.iter().filter(|(_, e)| *e >= bounds[0] && *e <= bounds[1]).count();
    Some(Consistency {
        runs: m,
        bounds,
        confidence,
        in_bounds: inside as f64 / series.len() as f64,
        mean: series.iter().map(|(_, e)| e).sum::<f64>() / series.len() as f64,
        steps: series.len(),
        series,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_of_one_run_are_the_chi2_3_bounds() {
        let [lo, hi] = average_nees_bounds(0.95, 3, 1);
        assert!((lo - 0.2158).abs() < 1e-4 && (hi - 9.3484).abs() < 1e-4);
        // They narrow around 3 as runs are added.
        let [lo, hi] = average_nees_bounds(0.95, 3, 50);
        assert!(lo > 2.0 && hi < 4.0);
    }

    #[test]
    fn averages_only_common_stamps() {
        let a = [(0, 1.0), (10, 2.0), (20, 30.0)];
        let b = [(10, 4.0), (20, 4.0), (30, 1.0)];
        let c = consistency(&[&a, &b], 0.95).unwrap();
        assert_eq!(c.steps, 2);
        assert_eq!(c.series, vec![(10e-9, 3.0), (20e-9, 17.0)]);
        assert_eq!(c.in_bounds, 0.5);
        assert!(consistency(&[], 0.95).is_none());
    }
}
