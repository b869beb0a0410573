//! Timestamp association of ground truth and estimate, as evo's `--t_max_diff` matching.
//!
//! Each ground-truth pose is matched to the estimate nearest in time, if it is within
//! `max_diff` (inclusive); on a tie the earlier estimate wins (as evo's binary search). Truth
//! poses without a close estimate are dropped; an estimate may serve several truth poses.
//! evo matches the *shorter* trajectory's poses into the longer one, which is the same as this
//! when the estimate is at least as dense as the truth.

use eskf::Time;

/// A matched pair: indices into the truth and the estimate slices.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pair {
    pub truth: usize,
    pub estimate: usize,
}

/// Matches each truth time to the nearest estimate time within `max_diff_ns`.
/// Both slices must be sorted (non-decreasing); the caller checks that.
pub fn associate(truth: &[Time], estimate: &[Time], max_diff_ns: i64) -> Vec<Pair> {
    let mut pairs = Vec::with_capacity(truth.len());
    for (i, t) in truth.iter().enumerate() {
        // First estimate strictly after t; its predecessor is at or before t.
        let upper = estimate.partition_point(|e| e.nanos() <= t.nanos());
        let after = estimate.get(upper).map(|e| (upper, e.nanos() - t.nanos()));
        let before = upper.checked_sub(1).and_then(|j| estimate.get(j).map(|e| (j, t.nanos() - e.nanos())));
        // Among equal times partition_point lands after the run; take its first element.
        let before = before.map(|(j, d)| {
            let first = estimate[..=j].partition_point(|e| e.nanos() < estimate[j].nanos());
            (first, d)
        });
        let best = match (before, after) {
            (Some(b), Some(a)) => Some(if b.1 <= a.1 { b } else { a }),
            (b, a) => b.or(a),
        };
        if let Some((j, d)) = best {
            if d <= max_diff_ns {
                pairs.push(Pair { truth: i, estimate: j });
            }
        }
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(s: &[f64]) -> Vec<Time> {
        s.iter().map(|&x| Time::from_secs_f64(x)).collect()
    }

    #[test]
    fn nearest_within_tolerance_and_ties_to_earlier() {
        let gt = times(&[0.0, 1.0, 2.0, 3.0, 10.0]);
        let est = times(&[0.004, 0.9, 1.995, 2.005, 3.02]);
        let p = associate(&gt, &est, 10_000_000);
        let got: Vec<_> = p.iter().map(|p| (p.truth, p.estimate)).collect();
        // 1.0 is 0.1 s from 0.9: dropped; 2.0 ties between 1.995 and 2.005: earlier;
        // 3.0 is 0.02 s away: dropped; 10.0 is past the end: dropped.
        assert_eq!(got, vec![(0, 0), (2, 2)]);
    }

    #[test]
    fn tolerance_is_inclusive_and_empty_inputs_give_no_pairs() {
        let gt = [Time::from_nanos(100)];
        assert_eq!(associate(&gt, &[Time::from_nanos(110)], 10).len(), 1);
        assert!(associate(&gt, &[Time::from_nanos(111)], 10).is_empty());
        assert!(associate(&gt, &[], 10).is_empty());
        assert!(associate(&[], &gt, 10).is_empty());
    }

    #[test]
    fn duplicate_estimate_times_take_the_first() {
        let gt = [Time::from_nanos(100)];
        let est = [Time::from_nanos(90), Time::from_nanos(100), Time::from_nanos(100)];
        assert_eq!(associate(&gt, &est, 5)[0].estimate, 1);
    }
}
