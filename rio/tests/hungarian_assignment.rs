//! The assignment against brute force: as many pairs as the allowed entries permit,
//! then the least total cost.

use nalgebra::DMatrix;
use proptest::prelude::*;
use rio::matching::hungarian::{assign, assign_with, Assignment};

/// (pair count, total cost) of the best matching by exhaustive search.
fn brute_force(costs: &DMatrix<f64>, gate: f64) -> (usize, f64) {
    fn search(
        row: usize,
        costs: &DMatrix<f64>,
        gate: f64,
        used: &mut Vec<bool>,
        count: usize,
        cost: f64,
    ) -> (usize, f64) {
        if row == costs.nrows() {
            return (count, cost);
        }
        let mut best = search(row + 1, costs, gate, used, count, cost);
        for col in 0..costs.ncols() {
            let c = costs[(row, col)];
            if used[col] || !c.is_finite() || c > gate {
                continue;
            }
            used[col] = true;
            let candidate = search(row + 1, costs, gate, used, count + 1, cost + c);
            used[col] = false;
            if candidate.0 > best.0 || (candidate.0 == best.0 && candidate.1 < best.1) {
                best = candidate;
            }
        }
        best
    }
    search(0, costs, gate, &mut vec![false; costs.ncols()], 0, 0.0)
}

fn check_valid(costs: &DMatrix<f64>, gate: f64, a: &Assignment) {
    let mut rows = vec![false; costs.nrows()];
    let mut cols = vec![false; costs.ncols()];
    for &(r, c) in &a.pairs {
        assert!(!rows[r] && !cols[c], "not one-to-one: {:?}", a.pairs);
        rows[r] = true;
        cols[c] = true;
        assert!(costs[(r, c)].is_finite() && costs[(r, c)] <= gate, "forbidden pair ({r}, {c})");
    }
    assert!(a.pairs.windows(2).all(|w| w[0].0 < w[1].0), "pairs sorted by row");
    let sum: f64 = a.pairs.iter().map(|&(r, c)| costs[(r, c)]).sum();
    assert_eq!(a.total_cost, sum);
}

fn check_optimal(costs: &DMatrix<f64>, gate: f64) {
    let a = assign(costs, gate);
    check_valid(costs, gate, &a);
    let (count, cost) = brute_force(costs, gate);
    assert_eq!(a.pairs.len(), count, "pair count; costs {costs}, pairs {:?}", a.pairs);
    assert!((a.total_cost - cost).abs() <= 1e-9 * (1.0 + cost.abs()), "cost {} vs {cost}; {costs}", a.total_cost);
}

#[test]
fn rectangular_both_ways() {
    let wide = DMatrix::from_row_slice(2, 4, &[5.0, 3.0, 8.0, 1.0, 2.0, 9.0, 1.0, 0.5]);
    let a = assign(&wide, f64::INFINITY);
    assert_eq!(a.pairs, vec![(0, 3), (1, 2)]);
    assert_eq!(a.total_cost, 2.0);
    let tall = wide.transpose();
    let b = assign(&tall, f64::INFINITY);
    assert_eq!(b.pairs, vec![(2, 1), (3, 0)]);
    assert_eq!(b.total_cost, 2.0);
    check_optimal(&wide, f64::INFINITY);
    check_optimal(&tall, 4.0);
}

#[test]
fn all_forbidden_rows_and_columns_stay_unmatched() {
    let inf = f64::INFINITY;
    let costs = DMatrix::from_row_slice(3, 3, &[1.0, inf, 2.0, inf, inf, inf, 3.0, inf, 0.5]);
    let a = assign(&costs, f64::INFINITY);
    assert_eq!(a.pairs, vec![(0, 0), (2, 2)]);
    assert_eq!(a.total_cost, 1.5);
    // The gate does the same as infinities.
    let gated = costs.map(|c| if c.is_finite() { c } else { 100.0 });
    assert_eq!(assign(&gated, 10.0), a);
}

#[test]
fn ties_are_optimal_and_deterministic() {
    let equal = DMatrix::from_element(4, 4, 1.0);
    let a = assign(&equal, f64::INFINITY);
    assert_eq!(a.pairs.len(), 4);
    assert_eq!(a.total_cost, 4.0);
    assert_eq!(assign(&equal, f64::INFINITY), a);
    let two_optima = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]).add_scalar(0.0);
    assert_eq!(assign(&two_optima, f64::INFINITY).pairs, vec![(0, 0), (1, 1)]);
    let swapped_tie = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
    check_optimal(&swapped_tie, f64::INFINITY);
}

#[test]
fn negative_costs_and_closure_form() {
    let costs = DMatrix::from_row_slice(2, 3, &[-1.0, -5.0, 0.0, -4.0, -2.0, -3.0]);
    check_optimal(&costs, f64::INFINITY);
    let a = assign_with(2, 3, f64::INFINITY, |r, c| costs[(r, c)]);
    assert_eq!(a, assign(&costs, f64::INFINITY));
    assert_eq!(a.total_cost, -9.0);
}

#[test]
fn greedy_would_fail_here() {
    // Row 0 takes column 0 greedily (cost 1), which forces row 1 onto 10.
    let costs = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 10.0]);
    let a = assign(&costs, f64::INFINITY);
    assert_eq!(a.pairs, vec![(0, 1), (1, 0)]);
    assert_eq!(a.total_cost, 4.0);
}

/// Maximum matching size by Kuhn's augmenting paths, for sizes brute force cannot reach.
fn maximum_matching_size(allowed: &DMatrix<bool>) -> usize {
    fn augment(row: usize, allowed: &DMatrix<bool>, seen: &mut [bool], row_of_col: &mut [Option<usize>]) -> bool {
        for col in 0..allowed.ncols() {
            if allowed[(row, col)] && !seen[col] {
                seen[col] = true;
                if row_of_col[col].is_none_or(|other| augment(other, allowed, seen, row_of_col)) {
                    row_of_col[col] = Some(row);
                    return true;
                }
            }
        }
        false
    }
    let mut row_of_col = vec![None; allowed.ncols()];
    (0..allowed.nrows()).filter(|&r| augment(r, allowed, &mut vec![false; allowed.ncols()], &mut row_of_col)).count()
}

#[test]
fn large_gated_problems_keep_the_maximum_number_of_pairs() {
    let mut rng = sensors::trajectory::GaussianRng::new(12);
    for (rows, cols, gate) in [(40, 60, 0.5), (60, 40, 1.0), (80, 80, 0.3), (50, 50, 2.0)] {
        let costs = DMatrix::from_fn(rows, cols, |_, _| rng.uniform() * 10.0);
        let a = assign(&costs, gate);
        check_valid(&costs, gate, &a);
        assert_eq!(a.pairs.len(), maximum_matching_size(&costs.map(|c| c <= gate)), "{rows} x {cols}, gate {gate}");
    }
}

/// Release timing probe: `cargo test -p rio --release --test hungarian_assignment -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing_100_by_100() {
    let mut rng = sensors::trajectory::GaussianRng::new(3);
    for (rows, cols, gate) in
        [(100, 100, f64::INFINITY), (100, 100, 1.0), (100, 100, 0.2), (150, 150, 1.0), (60, 150, 1.0)]
    {
        let costs = DMatrix::from_fn(rows, cols, |_, _| rng.uniform() * 10.0);
        let mut samples = Vec::new();
        for _ in 0..15 {
            let start = std::time::Instant::now();
            std::hint::black_box(assign(&costs, gate));
            samples.push(start.elapsed().as_secs_f64());
        }
        samples.sort_by(f64::total_cmp);
        println!("{rows} x {cols}, gate {gate}: median {:.0} us", samples[samples.len() / 2] * 1e6);
    }
}

fn cases() -> u32 {
    if std::env::var("CI").is_ok() {
        32
    } else {
        256
    }
}

fn cost_matrix() -> impl Strategy<Value = DMatrix<f64>> {
    (0usize..6, 0usize..6).prop_flat_map(|(rows, cols)| {
        // Small integer costs make ties common; None is a forbidden entry.
        proptest::collection::vec(proptest::option::weighted(0.7, -3i32..10), rows * cols).prop_map(move |entries| {
            DMatrix::from_iterator(
                rows,
                cols,
                entries.into_iter().map(|e| e.map_or(f64::INFINITY, |c| c as f64 + 0.25 * (c % 3) as f64)),
            )
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn matches_brute_force(costs in cost_matrix(), gate in proptest::option::of(-2i32..10)) {
        let gate = gate.map_or(f64::INFINITY, f64::from);
        check_optimal(&costs, gate);
    }

    #[test]
    fn matches_brute_force_on_real_costs(costs in (1usize..6, 1usize..6).prop_flat_map(|(r, c)| {
        proptest::collection::vec(0.0..100.0f64, r * c).prop_map(move |v| DMatrix::from_vec(r, c, v))
    }), gate in 0.0..120.0f64) {
        check_optimal(&costs, gate);
    }
}
