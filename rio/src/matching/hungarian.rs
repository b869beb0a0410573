//! One-to-one assignment on a rectangular cost matrix with forbidden pairs: the
//! Hungarian method in its shortest-augmenting-path form (Kuhn–Munkres with
//! potentials, as in Jonker–Volgenant), O(n² m) for n = min(rows, cols), m = max.
//!
//! A pair is allowed when its cost is finite and at most the gate. The result
//! matches as many rows as the allowed pairs permit and, among all matchings of
//! that size, has the least total cost. (Minimising cost alone would prefer
//! matching nothing; solving the full problem and dropping gated pairs afterwards
//! can lose pairs.) This is done exactly, without a "big M" that would swamp the
//! real costs' precision: each row may also take a private "unassigned" column, and
//! costs are compared lexicographically as (unassigned rows, total cost).

use nalgebra::DMatrix;
use std::ops::{Add, Sub};

/// Matched (row, column) pairs, ascending by row, and their summed cost.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Assignment {
    pub pairs: Vec<(usize, usize)>,
    pub total_cost: f64,
}

/// Assigns rows to columns of `costs`; pairs with a non-finite cost or a cost above
/// `gate` are forbidden (`gate = f64::INFINITY` forbids only non-finite costs; a
/// NaN gate forbids everything). Ties are broken deterministically.
pub fn assign(costs: &DMatrix<f64>, gate: f64) -> Assignment {
    assign_with(costs.nrows(), costs.ncols(), gate, |r, c| costs[(r, c)])
}

/// [`assign`] for a cost given as a function of (row, column), so callers need not
/// build a matrix.
pub fn assign_with(rows: usize, cols: usize, gate: f64, cost: impl Fn(usize, usize) -> f64) -> Assignment {
    let transpose = rows > cols;
    let (n, m) = if transpose { (cols, rows) } else { (rows, cols) };
    let allowed = |i: usize, j: usize| {
        let value = if transpose { cost(j, i) } else { cost(i, j) };
        (value.is_finite() && value <= gate).then_some(value)
    };
    let mut pairs = shortest_augmenting_paths(&AllowedEdges::new(n, m, allowed));
    if transpose {
        pairs.iter_mut().for_each(|pair| *pair = (pair.1, pair.0));
    }
    pairs.sort_unstable();
    let total_cost = pairs.iter().map(|&(r, c)| cost(r, c)).sum();
    Assignment { pairs, total_cost }
}

/// A cost in the lexicographic order (unassigned rows first, then the real cost):
/// an ordered group, so the Hungarian potentials work on it unchanged.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LexCost {
    unassigned: i64,
    cost: f64,
}

impl LexCost {
    const ZERO: LexCost = LexCost { unassigned: 0, cost: 0.0 };
    const INFINITE: LexCost = LexCost { unassigned: i64::MAX, cost: f64::INFINITY };

    fn less_than(self, other: LexCost) -> bool {
        self.unassigned < other.unassigned || (self.unassigned == other.unassigned && self.cost < other.cost)
    }

    fn is_infinite(self) -> bool {
        self.unassigned == i64::MAX
    }
}

impl Add for LexCost {
    type Output = LexCost;
    fn add(self, o: LexCost) -> LexCost {
        LexCost { unassigned: self.unassigned + o.unassigned, cost: self.cost + o.cost }
    }
}

impl Sub for LexCost {
    type Output = LexCost;
    fn sub(self, o: LexCost) -> LexCost {
        LexCost { unassigned: self.unassigned - o.unassigned, cost: self.cost - o.cost }
    }
}

/// The allowed pairs of an `n × m` problem (`n ≤ m`) as per-row lists, each row
/// ending with its private "unassigned" column `m + 1 + i` (1-based columns; 0 is
/// the search root). Gated problems are sparse, and the search below then only
/// touches the columns it can reach.
struct AllowedEdges {
    n: usize,
    m: usize,
    row_start: Vec<usize>,
    edges: Vec<(usize, LexCost)>,
}

impl AllowedEdges {
    fn new(n: usize, m: usize, allowed: impl Fn(usize, usize) -> Option<f64>) -> Self {
        let mut row_start = Vec::with_capacity(n + 1);
        let mut edges = Vec::new();
        for i in 0..n {
            row_start.push(edges.len());
            edges.extend((0..m).filter_map(|j| allowed(i, j).map(|cost| (j + 1, LexCost { unassigned: 0, cost }))));
            edges.push((m + 1 + i, LexCost { unassigned: 1, cost: 0.0 }));
        }
        row_start.push(edges.len());
        AllowedEdges { n, m, row_start, edges }
    }

    /// Edges of 1-based row `row`.
    fn of_row(&self, row: usize) -> &[(usize, LexCost)] {
        &self.edges[self.row_start[row - 1]..self.row_start[row]]
    }
}

/// Successive shortest augmenting paths with potentials (Dijkstra on reduced
/// costs), one search per row. Returns (row, col) pairs of real columns, 0-based.
fn shortest_augmenting_paths(graph: &AllowedEdges) -> Vec<(usize, usize)> {
    let (n, m) = (graph.n, graph.m);
    let columns = m + n;
    let mut row_potential = vec![LexCost::ZERO; n + 1];
    let mut col_potential = vec![LexCost::ZERO; columns + 1];
    let mut row_of_col = vec![0usize; columns + 1]; // 0: free
    let mut previous_col = vec![0usize; columns + 1];
    let mut min_slack = vec![LexCost::INFINITE; columns + 1];
    let mut in_tree = vec![false; columns + 1];
    // Columns with finite slack in the current search: the only candidates for the
    // next step, and the only entries to reset afterwards.
    let mut touched: Vec<usize> = Vec::with_capacity(columns);

    for row in 1..=n {
        row_of_col[0] = row;
        let mut col = 0;
        loop {
            in_tree[col] = true;
            let tree_row = row_of_col[col];
            for &(j, edge) in graph.of_row(tree_row) {
                if in_tree[j] {
                    continue;
                }
                let slack = edge - row_potential[tree_row] - col_potential[j];
                if slack.less_than(min_slack[j]) {
                    if min_slack[j].is_infinite() {
                        touched.push(j);
                    }
                    min_slack[j] = slack;
                    previous_col[j] = col;
                }
            }
            let mut delta = LexCost::INFINITE;
            let mut next_col = 0;
            for &j in &touched {
                let better = min_slack[j].less_than(delta) || (min_slack[j] == delta && j < next_col);
                if !in_tree[j] && better {
                    delta = min_slack[j];
                    next_col = j;
                }
            }
            if next_col == 0 {
                // Unreachable: the row's own unassigned column is always free. Leave
                // the row unmatched rather than loop.
                break;
            }
            row_potential[row] = row_potential[row] + delta;
            for &j in &touched {
                if in_tree[j] {
                    row_potential[row_of_col[j]] = row_potential[row_of_col[j]] + delta;
                    col_potential[j] = col_potential[j] - delta;
                } else {
                    min_slack[j] = min_slack[j] - delta;
                }
            }
            col = next_col;
            if row_of_col[col] == 0 {
                break;
            }
        }
        for &j in &touched {
            min_slack[j] = LexCost::INFINITE;
            in_tree[j] = false;
        }
        in_tree[0] = false;
        touched.clear();
        if col == 0 || row_of_col[col] != 0 {
            continue;
        }
        // Augment along the alternating path back to the root.
        while col != 0 {
            let before = previous_col[col];
            row_of_col[col] = row_of_col[before];
            col = before;
        }
    }
    (1..=m).filter(|&j| row_of_col[j] != 0).map(|j| (row_of_col[j] - 1, j - 1)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_textbook_case() {
        let costs = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 3.0, 2.0, 0.0, 5.0, 3.0, 2.0, 2.0]);
        let a = assign(&costs, f64::INFINITY);
        assert_eq!(a.pairs, vec![(0, 1), (1, 0), (2, 2)]);
        assert_eq!(a.total_cost, 5.0);
    }

    #[test]
    fn gating_prefers_more_pairs_over_lower_cost() {
        // Rows A, B both fit column 0 only; A also fits column 1. Both must be matched.
        let inf = f64::INFINITY;
        let costs = DMatrix::from_row_slice(2, 2, &[1.0, 9.0, 2.0, inf]);
        assert_eq!(assign(&costs, f64::INFINITY).pairs, vec![(0, 1), (1, 0)]);
        // The gate 5 forbids (0, 1): one pair, the cheaper one.
        assert_eq!(assign(&costs, 5.0).pairs, vec![(0, 0)]);
    }

    #[test]
    fn competing_rows_for_one_column_pick_the_cheaper() {
        let costs = DMatrix::from_row_slice(2, 1, &[10.0, 1.0]);
        assert_eq!(assign(&costs, f64::INFINITY).pairs, vec![(1, 0)]);
        let costs = DMatrix::from_row_slice(1, 2, &[10.0, 1.0]);
        assert_eq!(assign(&costs, f64::INFINITY).pairs, vec![(0, 1)]);
    }

    #[test]
    fn empty_and_all_forbidden() {
        assert_eq!(assign(&DMatrix::zeros(0, 0), 1.0), Assignment::default());
        assert_eq!(assign(&DMatrix::zeros(0, 4), 1.0), Assignment::default());
        assert_eq!(assign(&DMatrix::zeros(3, 0), 1.0), Assignment::default());
        let forbidden = DMatrix::from_element(3, 4, f64::NAN);
        assert_eq!(assign(&forbidden, f64::INFINITY), Assignment::default());
        assert_eq!(assign(&DMatrix::zeros(3, 3), f64::NAN), Assignment::default());
    }
}
