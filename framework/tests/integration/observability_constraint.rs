//! The observability-constrained update: it adds no information along the
//! unobservable directions N, N follows every layout change as a dense reference
//! computes it, and switched off (or with N = 0) nothing changes, bit for bit.

use crate::support::dense;
use eskf::strategies::{random_filter, FilterSpec, RandomFilter};
use eskf::{AnyBlockId, Filter, FilterOptions, Gating, Linearization, ProcessModel, Result, State, Transition};
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use proptest::prelude::*;

fn cases() -> ProptestConfig {
    ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 48 } else { 192 })
}

fn random_matrix(rows: usize, cols: usize, seed: &[f64], salt: usize) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| {
        let a = seed[(i * 31 + j * 17 + salt * 7) % seed.len()];
        let b = seed[(i * 13 + j * 29 + salt * 11 + 5) % seed.len()];
        a + 0.5 * b * b - 0.1 * (salt % 3) as f64
    })
}

/// The estimated blocks picked by the bits of `mask`.
fn picked(f: &Filter, mask: u64) -> Vec<AnyBlockId> {
    f.state()
        .estimated_blocks()
        .into_iter()
        .enumerate()
        .filter(|(i, _)| mask >> (i % 64) & 1 == 1)
        .map(|p| p.1)
        .collect()
}

/// Random rows of N (k columns) for the blocks in `blocks`.
fn random_directions(f: &Filter, blocks: &[AnyBlockId], k: usize, seed: &[f64]) -> Vec<(AnyBlockId, DMatrix<f64>)> {
    blocks.iter().enumerate().map(|(i, &b)| (b, random_matrix(f.state().dof(b).unwrap(), k, seed, i + 1))).collect()
}

/// A random linearisation over `blocks`; returns it and its compact H (columns in
/// the blocks' order) and the error-state index of each column.
fn random_linearization(
    f: &Filter,
    blocks: &[AnyBlockId],
    rows: usize,
    seed: &[f64],
) -> (Linearization, DMatrix<f64>, Vec<usize>) {
    let mut lin = Linearization::new(rows);
    let mut index = Vec::new();
    let mut columns = Vec::new();
    for (i, &b) in blocks.iter().enumerate() {
        let hb = random_matrix(rows, f.state().dof(b).unwrap(), seed, 40 + i);
        lin.set_jacobian(b, 0, &hb);
        index.extend(f.state().error_range(b).unwrap());
        columns.push(hb);
    }
    let h = DMatrix::from_fn(rows, index.len(), |r, c| {
        let mut c = c;
        for hb in &columns {
            if c < hb.ncols() {
                return hb[(r, c)];
            }
            c -= hb.ncols();
        }
        unreachable!()
    });
    for i in 0..rows {
        lin.residual[i] = 0.3 * seed[(i * 7 + 3) % seed.len()];
        lin.set_variance(i, 0.05 + 0.02 * i as f64);
    }
    (lin, h, index)
}

fn p_of(f: &mut Filter) -> DMatrix<f64> {
    dense::to_nalgebra(f.covariance().matrix())
}

fn n_of(f: &Filter) -> DMatrix<f64> {
    dense::to_nalgebra(f.unobservable_directions().expect("constraint on").matrix())
}

/// The information along N: `Nᵀ P⁻¹ N`.
fn information(p: &DMatrix<f64>, n: &DMatrix<f64>) -> DMatrix<f64> {
    n.transpose() * p.clone().cholesky().expect("P positive definite").solve(n)
}

/// The dense textbook constraint `H* = H − H N_S (N_Sᵀ N_S)⁺ N_Sᵀ` (full width).
fn constrained_reference(h: &DMatrix<f64>, n: &DMatrix<f64>) -> DMatrix<f64> {
    let gram = n.transpose() * n;
    let pinv = gram.clone().pseudo_inverse(1e-12 * gram.norm().max(1e-300)).unwrap();
    h - h * n * pinv * n.transpose()
}

/// G of the error reset: `I − ½[δθ]×` on every SO(3) block, I elsewhere.
fn reset_jacobian(s: &State, dx: &[f64]) -> DMatrix<f64> {
    let n = s.dim();
    let mut g = DMatrix::<f64>::identity(n, n);
    for b in s.blocks() {
        if let (Some(o), true) = (b.offset, b.type_name.contains("Quaternion")) {
            let d = Vector3::new(dx[o], dx[o + 1], dx[o + 2]);
            g.view_mut((o, o), (3, 3)).copy_from(&(Matrix3::identity() - eskf::so3::hat(&d) * 0.5));
        }
    }
    g
}

/// A process model with a given Φ over given blocks (values do not move).
struct Linear {
    blocks: Vec<AnyBlockId>,
    phi: DMatrix<f64>,
}

impl ProcessModel for Linear {
    type Input = ();
    fn name(&self) -> &str {
        "linear"
    }
    fn blocks(&self) -> &[AnyBlockId] {
        &self.blocks
    }
    fn propagate(&self, _: &mut State, _: &(), out: &mut Transition) -> Result<()> {
        let k = self.phi.nrows();
        out.phi = self.phi.clone();
        out.q = DMatrix::identity(k, k) * 1e-3;
        Ok(())
    }
}

/// Φ of `model` embedded in the full error state (the model's block order is its own).
fn full_transition(s: &State, model: &Linear) -> DMatrix<f64> {
    let rows: Vec<usize> = model.blocks.iter().flat_map(|&b| s.error_range(b).unwrap()).collect();
    let n = s.dim();
    let mut big = DMatrix::identity(n, n);
    for (a, &i) in rows.iter().enumerate() {
        for (b, &j) in rows.iter().enumerate() {
            big[(i, j)] = model.phi[(a, b)];
        }
    }
    big
}

fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    a.shape() == b.shape() && dense::max_abs_diff(a, b) <= tol * b.abs().max().max(1.0)
}

proptest! {
    #![proptest_config(cases())]

    /// In information form `P⁺⁻¹ = P⁻¹ + H*ᵀ R⁻¹ H*` with `H* N = 0`, so `Nᵀ P⁻¹ N` is
    /// unchanged by a constrained update (error reset included), while the same
    /// linearisation unconstrained adds exactly `Nᵀ Hᵀ R⁻¹ H N`.
    #[test]
    fn a_constrained_update_adds_no_information_along_n(
        rf in random_filter(FilterSpec::default()),
        n_mask in 1u64..u64::MAX,
        h_mask in 1u64..u64::MAX,
        k in 1usize..5,
        rows in 1usize..10,
        seed in proptest::collection::vec(-1.0..1.0f64, 16..64),
    ) {
        let mut constrained = rf.filter;
        let n_blocks = picked(&constrained, n_mask);
        let h_blocks = picked(&constrained, h_mask);
        prop_assume!(!n_blocks.is_empty() && !h_blocks.is_empty());
        let mut unconstrained = constrained.clone();
        *unconstrained.options_mut() = FilterOptions { reset_jacobian: false, ..Default::default() };
        constrained.set_unobservable_directions(&random_directions(&constrained, &n_blocks, k, &seed)).unwrap();
        let n0 = n_of(&constrained);
        let (lin, h, index) = random_linearization(&constrained, &h_blocks, rows, &seed);
        let p0 = p_of(&mut constrained);
        let info0 = information(&p0, &n0);

        prop_assert!(constrained.apply("random", &lin, Gating::Off).unwrap().applied);
        let info_c = information(&p_of(&mut constrained), &n_of(&constrained));
        let scale = info0.abs().max().max(1.0);
        prop_assert!(close(&info_c, &info0, 1e-7), "constrained gained {:.3e} (of {scale:.3e})", dense::max_abs_diff(&info_c, &info0));

        unconstrained.apply("random", &lin, Gating::Off).unwrap();
        let info_u = information(&p_of(&mut unconstrained), &n0);
        let hn = dense::widen(p0.nrows(), &index, &h) * &n0;
        let gained = hn.transpose() * lin.noise.to_matrix().try_inverse().unwrap() * &hn;
        prop_assert!(close(&(&info_u - &info0), &gained, 1e-6), "unconstrained gain differs from Nᵀ Hᵀ R⁻¹ H N");
        prop_assume!(hn.abs().max() > 1e-6);
        prop_assert!(gained.trace() > 0.0);
    }

    /// Through propagation, cloning, augmentation, an update with its error reset,
    /// removal, stop/start of estimation and a new block, N equals the dense
    /// reference; and the constrained update equals the dense textbook update with
    /// `H* = H − H N_S (N_Sᵀ N_S)⁺ N_Sᵀ`.
    #[test]
    fn n_follows_every_operation_as_the_dense_reference(
        rf in random_filter(FilterSpec::default()),
        prop_mask in 1u64..u64::MAX,
        k in 1usize..4,
        rows in 1usize..8,
        which in any::<prop::sample::Index>(),
        seed in proptest::collection::vec(-1.0..1.0f64, 16..64),
    ) {
        let RandomFilter { mut filter, position, orientation, others, .. } = rf;
        let f = &mut filter;
        let all = f.state().estimated_blocks();
        f.set_unobservable_directions(&random_directions(f, &all, k, &seed)).unwrap();
        let mut n_ref = n_of(f);

        // Propagation over a subset, listed in reverse error-state order.
        let mut blocks = picked(f, prop_mask);
        blocks.reverse();
        let d: usize = blocks.iter().map(|&b| f.state().dof(b).unwrap()).sum();
        let model = Linear { blocks, phi: DMatrix::identity(d, d) + random_matrix(d, d, &seed, 3) * 0.3 };
        n_ref = full_transition(f.state(), &model) * n_ref;
        f.propagate(&model, &()).unwrap();
        prop_assert!(close(&n_of(f), &n_ref, 1e-12), "propagation");

        // Cloning the pose copies its rows.
        let pose: Vec<usize> = [position.any(), orientation.any()].iter().flat_map(|&b| f.state().error_range(b).unwrap()).collect();
        f.clone_blocks(&[position.any(), orientation.any()], &["p'".into(), "q'".into()]).unwrap();
        n_ref = DMatrix::from_fn(n_ref.nrows() + 6, k, |r, c| n_ref[(if r < n_ref.nrows() { r } else { pose[r - n_ref.nrows()] }, c)]);
        prop_assert!(close(&n_of(f), &n_ref, 1e-12), "cloning");

        // Augmentation: J N of the sources; the noise does not enter.
        let (jp, jq) = (random_matrix(3, 3, &seed, 5), random_matrix(3, 3, &seed, 6));
        let big_j = {
            let mut j = DMatrix::zeros(3, f.state().dim());
            j.view_mut((0, pose[0]), (3, 3)).copy_from(&jp);
            j.view_mut((0, pose[3]), (3, 3)).copy_from(&jq);
            j
        };
        let noise = DMatrix::identity(3, 3) * 0.01;
        f.augment("l", eskf::BlockKind::Augmented, Vector3::new(1.0, 2.0, 3.0), &[(position.any(), jp), (orientation.any(), jq)], Some((&noise, &noise))).unwrap();
        n_ref = DMatrix::from_fn(n_ref.nrows() + 3, k, |r, c| if r < n_ref.nrows() { n_ref[(r, c)] } else { (&big_j * &n_ref)[(r - n_ref.nrows(), c)] });
        prop_assert!(close(&n_of(f), &n_ref, 1e-12), "augmentation");

        // An update (constrained, then reset): P as the dense update with H*, N ← G N.
        let (lin, h, index) = random_linearization(f, &[position.any(), orientation.any()], rows, &seed);
        let p0 = p_of(f);
        let before = f.state().clone();
        f.apply("random", &lin, Gating::Off).unwrap();
        // N restricted to the measured rows (H is zero outside them).
        let mut n_s = DMatrix::zeros(p0.nrows(), k);
        for &i in &index {
            n_s.set_row(i, &n_ref.row(i));
        }
        let h_star = constrained_reference(&dense::widen(p0.nrows(), &index, &h), &n_s);
        let (p_upd, dx) = dense::update(&p0, &h_star, &lin.residual, &lin.noise.to_matrix());
        let g = reset_jacobian(f.state(), dx.as_slice());
        prop_assert!(close(&p_of(f), &(&g * p_upd * g.transpose()), 1e-8), "constrained update");
        let dx_got = DVector::from_vec(f.state().boxminus(&before).unwrap());
        prop_assert!((dx_got - &dx).abs().max() < 1e-8, "correction");
        n_ref = &g * n_ref;
        prop_assert!(close(&n_of(f), &n_ref, 1e-12), "error reset");

        // Removal drops the block's rows.
        let victims = f.state().estimated_blocks();
        let victim = victims[which.index(victims.len())];
        let r = f.state().error_range(victim).unwrap();
        f.remove(victim).unwrap();
        n_ref = n_ref.remove_rows(r.start, r.len());
        prop_assert!(close(&n_of(f), &n_ref, 1e-12), "removal");

        // Stop and start estimating: rows dropped, then zero rows at the end.
        if let Some(&b) = others.iter().find(|&&b| f.state().contains(b)) {
            let r = f.state().error_range(b).unwrap();
            f.stop_estimating(b).unwrap();
            n_ref = n_ref.remove_rows(r.start, r.len());
            prop_assert!(close(&n_of(f), &n_ref, 1e-12), "stop estimating");
            let dof = f.state().dof(b).unwrap();
            f.start_estimating(b, &DMatrix::identity(dof, dof)).unwrap();
            n_ref = n_ref.clone().insert_rows(n_ref.nrows(), dof, 0.0);
            prop_assert!(close(&n_of(f), &n_ref, 1e-12), "start estimating");
        }

        // A new block gets zero rows, or the rows it is given.
        let extra = f.add_block("extra", Vector3::zeros(), &[1.0; 3]).unwrap();
        prop_assert!(f.unobservable_rows(extra).unwrap().iter().all(|&v| v == 0.0));
        let given = random_matrix(3, k, &seed, 9);
        f.set_unobservable_rows(extra, &given).unwrap();
        prop_assert_eq!(f.unobservable_rows(extra).unwrap(), given);
        prop_assert_eq!(f.unobservable_directions().unwrap().dim(), f.state().dim());
    }

    /// Off (the default), or on with N = 0, every operation gives the same bits.
    #[test]
    fn zero_directions_change_nothing_bit_for_bit(
        rf in random_filter(FilterSpec::default()),
        rows in 1usize..8,
        seed in proptest::collection::vec(-1.0..1.0f64, 16..64),
    ) {
        let mut off = rf.filter;
        let mut zero = off.clone();
        let pose = [rf.position.any(), rf.orientation.any()];
        zero.set_unobservable_directions(&[(pose[0], DMatrix::zeros(3, 2))]).unwrap();
        let d = 6;
        let model = Linear { blocks: pose.to_vec(), phi: DMatrix::identity(d, d) + random_matrix(d, d, &seed, 3) * 0.3 };
        let (lin, _, _) = random_linearization(&off, &pose, rows, &seed);
        let jq = random_matrix(3, 3, &seed, 2);
        for f in [&mut off, &mut zero] {
            f.propagate(&model, &()).unwrap();
            f.clone_blocks(&pose, &["p'".into(), "q'".into()]).unwrap();
            f.augment("l", eskf::BlockKind::Augmented, Vector3::zeros(), &[(pose[1], jq.clone())], None).unwrap();
            f.apply("random", &lin, Gating::Whole { probability: 0.999 }).unwrap();
            f.remove(pose[0]).unwrap();
        }
        let (a, b) = (p_of(&mut off), p_of(&mut zero));
        prop_assert!(a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()));
        // Debug prints every value exactly (shortest round-trip form).
        prop_assert_eq!(format!("{:?}", off.state()), format!("{:?}", zero.state()));
        prop_assert!(n_of(&zero).iter().all(|&v| v == 0.0));
    }
}

#[test]
fn bad_directions_are_typed_errors() {
    use eskf::FilterError;
    let mut f = Filter::new();
    let p = f.add_block("p", Vector3::zeros(), &[1.0; 3]).unwrap().any();
    let fixed = f.add_parameter("c", 1.0).unwrap().any();
    assert!(matches!(f.unobservable_rows(p), Err(FilterError::NoUnobservableDirections)));
    assert!(matches!(f.set_unobservable_rows(p, &DMatrix::zeros(3, 1)), Err(FilterError::NoUnobservableDirections)));
    assert!(matches!(f.set_unobservable_directions(&[]), Err(FilterError::Dimension { .. })));
    assert!(matches!(f.set_unobservable_directions(&[(p, DMatrix::zeros(2, 1))]), Err(FilterError::Dimension { .. })));
    assert!(matches!(f.set_unobservable_directions(&[(p, DMatrix::zeros(3, 0))]), Err(FilterError::Dimension { .. })));
    assert!(matches!(
        f.set_unobservable_directions(&[(fixed, DMatrix::zeros(1, 1))]),
        Err(FilterError::NotEstimated(_))
    ));
    let twice = [(p, DMatrix::zeros(3, 1)), (p, DMatrix::zeros(3, 1))];
    assert!(matches!(f.set_unobservable_directions(&twice), Err(FilterError::DuplicateBlock(_))));
    let nan = DMatrix::from_element(3, 1, f64::NAN);
    assert!(matches!(f.set_unobservable_directions(&[(p, nan)]), Err(FilterError::NonFinite(_))));
    assert!(f.unobservable_directions().is_none(), "a failed call leaves the constraint off");
    f.set_unobservable_directions(&[(p, DMatrix::identity(3, 3))]).unwrap();
    assert!(matches!(f.set_unobservable_rows(p, &DMatrix::zeros(3, 2)), Err(FilterError::Dimension { .. })));
    f.clear_unobservable_directions();
    assert!(f.unobservable_directions().is_none());
}
