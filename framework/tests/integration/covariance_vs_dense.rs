//! The sparse-aware covariance operations agree with the dense textbook
//! versions (support/dense.rs) to 1e-9, over random layouts.

use crate::support::dense;
use eskf::strategies::{random_filter, FilterSpec, RandomFilter};
use eskf::{Filter, FilterOptions, Gating, Linearization, UpdateForm};
use faer::Mat;
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;

const TOL: f64 = 1e-9;

fn cases() -> ProptestConfig {
    ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 48 } else { 256 })
}

fn p_of(f: &mut Filter) -> DMatrix<f64> {
    dense::to_nalgebra(f.covariance().matrix())
}

/// Picks a random subset of the estimated blocks: their error-state indices (sorted).
fn subset(f: &Filter, mask: u64) -> (Vec<eskf::AnyBlockId>, Vec<usize>) {
    let mut ids = Vec::new();
    let mut index = Vec::new();
    for (i, b) in f.state().estimated_blocks().into_iter().enumerate() {
        if mask >> (i % 64) & 1 == 1 {
            index.extend(f.state().error_range(b).unwrap());
            ids.push(b);
        }
    }
    (ids, index)
}

fn with_options(mut rf: RandomFilter, form: UpdateForm) -> Filter {
    // The options under test on the same layout and covariance.
    *rf.filter.options_mut() = FilterOptions { update_form: form, reset_jacobian: false };
    rf.filter
}

fn random_matrix(rows: usize, cols: usize, seed: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| seed[(i * 31 + j * 17) % seed.len()] * (1.0 + ((i + 2 * j) % 3) as f64 * 0.1))
}

/// A linearisation with random Jacobians on `ids` (`cols` error-state columns in all), and
/// the same Jacobians side by side as one compact matrix.
fn random_jacobian(
    f: &Filter,
    ids: &[eskf::AnyBlockId],
    cols: usize,
    rows: usize,
    seed: &[f64],
) -> (Linearization, DMatrix<f64>) {
    let mut lin = Linearization::new(rows);
    let (mut col, mut h_compact) = (0, DMatrix::zeros(rows, cols));
    for b in ids {
        let dof = f.state().dof(*b).unwrap();
        let hb = random_matrix(rows, dof, &seed[col % seed.len()..]);
        h_compact.view_mut((0, col), (rows, dof)).copy_from(&hb);
        lin.set_jacobian(*b, 0, &hb);
        col += dof;
    }
    (lin, h_compact)
}

proptest! {
    #![proptest_config(cases())]

    /// Several deferred propagation steps of a block subset, then a flush, equal the
    /// same steps with full-size Φ.
    #[test]
    fn propagation_of_a_subset(rf in random_filter(FilterSpec::default()), mask in 1u64..u64::MAX, steps in 1usize..5, seed in proptest::collection::vec(-0.3..0.3f64, 16..64)) {
        let mut f = rf.filter;
        let (_, index) = subset(&f, mask);
        prop_assume!(!index.is_empty());
        let n = f.state().dim();
        let k = index.len();
        let mut reference = p_of(&mut f);
        let mut cov = f.covariance().to_owned();
        for s in 0..steps {
            let phi = DMatrix::identity(k, k) + random_matrix(k, k, &seed) * (0.3 + s as f64 * 0.1);
            let a = random_matrix(k, k, &seed);
            let q = &a * a.transpose() * 0.01;
            let (big_phi, big_q) = dense::embed(n, &index, &phi, &q);
            reference = dense::propagate(&reference, &big_phi, &big_q);
            let fphi = Mat::from_fn(k, k, |i, j| phi[(i, j)]);
            let fq = Mat::from_fn(k, k, |i, j| q[(i, j)]);
            cov.propagate(&index, fphi.as_ref(), fq.as_ref()).unwrap();
        }
        let got = dense::to_nalgebra(cov.matrix());
        prop_assert!(dense::max_abs_diff(&got, &reference) < TOL * reference.abs().max().max(1.0), "diff {}", dense::max_abs_diff(&got, &reference));
    }

    /// Process noise added to a range between deferred propagation steps (wholly inside,
    /// wholly outside or across the propagated set) equals the dense `P + Q` there.
    #[test]
    fn noise_between_deferred_steps(rf in random_filter(FilterSpec::default()), mask in 1u64..u64::MAX, steps in 1usize..5, at in 0.0..1.0f64, len in 1usize..7, seed in proptest::collection::vec(-0.3..0.3f64, 16..64)) {
        let mut f = rf.filter;
        let (_, index) = subset(&f, mask);
        prop_assume!(!index.is_empty());
        let n = f.state().dim();
        let k = index.len();
        let d = len.min(n);
        let start = ((n - d) as f64 * at) as usize;
        let mut reference = p_of(&mut f);
        let mut cov = f.covariance().to_owned();
        for s in 0..steps {
            let phi = DMatrix::identity(k, k) + random_matrix(k, k, &seed) * (0.3 + s as f64 * 0.1);
            let (big_phi, big_q) = dense::embed(n, &index, &phi, &DMatrix::zeros(k, k));
            reference = dense::propagate(&reference, &big_phi, &big_q);
            cov.propagate(&index, Mat::from_fn(k, k, |i, j| phi[(i, j)]).as_ref(), Mat::<f64>::zeros(k, k).as_ref()).unwrap();
            let a = random_matrix(d, d, &seed[s..]);
            let q = &a * a.transpose() * 0.01;
            let mut block = reference.view_mut((start, start), (d, d));
            block += &q;
            cov.add_noise(start..start + d, Mat::from_fn(d, d, |i, j| q[(i, j)]).as_ref()).unwrap();
        }
        let got = dense::to_nalgebra(cov.matrix());
        prop_assert!(dense::max_abs_diff(&got, &reference) < TOL * reference.abs().max().max(1.0), "diff {}", dense::max_abs_diff(&got, &reference));
    }

    /// An update with a compact Jacobian equals the dense Joseph-form update, in both forms.
    #[test]
    fn update_with_compact_jacobian(rf in random_filter(FilterSpec::default()), mask in 1u64..u64::MAX, rows in 1usize..12, seed in proptest::collection::vec(-1.0..1.0f64, 16..64), joseph in any::<bool>()) {
        let form = if joseph { UpdateForm::Joseph } else { UpdateForm::Standard };
        let mut f = with_options(rf, form);
        let (ids, index) = subset(&f, mask);
        prop_assume!(!index.is_empty());
        let n = f.state().dim();
        let (mut lin, h_compact) = random_jacobian(&f, &ids, index.len(), rows, &seed);
        for i in 0..rows {
            lin.residual[i] = seed[i % seed.len()] * 0.1;
            lin.set_variance(i, 0.05 + 0.01 * i as f64);
        }
        let p0 = p_of(&mut f);
        let before = f.state().clone();
        let report = f.apply("random", &lin, Gating::Off).unwrap();
        prop_assert!(report.applied);
        let noise = lin.noise.to_matrix();
        let (p_ref, dx_ref) = dense::update(&p0, &dense::widen(n, &index, &h_compact), &lin.residual, &noise);
        let got = p_of(&mut f);
        prop_assert!(dense::max_abs_diff(&got, &p_ref) < TOL * p0.abs().max().max(1.0), "P diff {}", dense::max_abs_diff(&got, &p_ref));
        let dx = DVector::from_vec(f.state().boxminus(&before).unwrap());
        prop_assert!((dx - dx_ref).abs().max() < 1e-8);
    }

    /// The prediction covariance of a compact Jacobian equals the dense `H P Hᵀ`.
    #[test]
    fn prediction_covariance_of_a_compact_jacobian(rf in random_filter(FilterSpec::default()), mask in 1u64..u64::MAX, rows in 1usize..8, seed in proptest::collection::vec(-1.0..1.0f64, 16..64)) {
        let mut f = rf.filter;
        let (ids, index) = subset(&f, mask);
        prop_assume!(!index.is_empty());
        let n = f.state().dim();
        let (lin, h_compact) = random_jacobian(&f, &ids, index.len(), rows, &seed);
        let h = dense::widen(n, &index, &h_compact);
        let p = p_of(&mut f);
        let want = &h * &p * h.transpose();
        let got = f.prediction_covariance(&lin).unwrap();
        prop_assert!(dense::max_abs_diff(&got, &want) < TOL * p.abs().max().max(1.0), "diff {}", dense::max_abs_diff(&got, &want));
    }

    /// With the reset Jacobian on, the update equals the dense update followed by
    /// `G P Gᵀ`, G = I − ½[δθ]× on every SO(3) block and I elsewhere.
    #[test]
    fn update_then_reset_jacobian(rf in random_filter(FilterSpec::default()), rows in 1usize..8, seed in proptest::collection::vec(-1.0..1.0f64, 16..64)) {
        let mut f = rf.filter;
        let ids = [rf.position.any(), rf.orientation.any()];
        let mut lin = Linearization::new(rows);
        lin.set_jacobian(ids[0], 0, &random_matrix(rows, 3, &seed));
        lin.set_jacobian(ids[1], 0, &random_matrix(rows, 3, &seed[3..]));
        for i in 0..rows {
            lin.residual[i] = seed[i % seed.len()];
            lin.set_variance(i, 0.05);
        }
        let n = f.state().dim();
        let mut index: Vec<usize> = f.state().error_range(ids[0]).unwrap().collect();
        index.extend(f.state().error_range(ids[1]).unwrap());
        let mut h = DMatrix::zeros(rows, 6);
        h.view_mut((0, 0), (rows, 3)).copy_from(lin.jacobian(ids[0]).unwrap());
        h.view_mut((0, 3), (rows, 3)).copy_from(lin.jacobian(ids[1]).unwrap());
        let p0 = p_of(&mut f);
        let (p_upd, dx) = dense::update(&p0, &dense::widen(n, &index, &h), &lin.residual, &lin.noise.to_matrix());
        let mut g = DMatrix::<f64>::identity(n, n);
        for b in f.state().blocks() {
            if let (Some(o), true) = (b.offset, b.type_name.contains("Quaternion")) {
                let d = nalgebra::Vector3::new(dx[o], dx[o + 1], dx[o + 2]);
                g.view_mut((o, o), (3, 3)).copy_from(&(nalgebra::Matrix3::identity() - eskf::so3::hat(&d) * 0.5));
            }
        }
        let p_upd_copy = p_upd.clone();
        let reference = &g * p_upd * g.transpose();
        f.apply("random", &lin, Gating::Off).unwrap();
        let got = p_of(&mut f);
        prop_assert!(dense::max_abs_diff(&got, &reference) < TOL * p0.abs().max().max(1.0), "diff {}", dense::max_abs_diff(&got, &reference));
        // The reset matters at this size of correction, so the test can tell it is there.
        prop_assert!(dense::max_abs_diff(&got, &p_upd_copy) > 1e-9 || dx.abs().max() < 1e-4);
    }

    /// Cloning, landmark augmentation and marginalisation equal their dense versions.
    #[test]
    fn augmentation_and_marginalisation(mut rf in random_filter(FilterSpec::default()), which in any::<prop::sample::Index>()) {
        let f = &mut rf.filter;
        // Cloning: J selects the pose rows.
        let p0 = p_of(f);
        let n = f.state().dim();
        let mut pose_idx: Vec<usize> = f.state().error_range(rf.position).unwrap().collect();
        pose_idx.extend(f.state().error_range(rf.orientation).unwrap());
        let mut j = DMatrix::zeros(6, n);
        for (r, &c) in pose_idx.iter().enumerate() { j[(r, c)] = 1.0; }
        let mut fifo = eskf::CloneFifo::new("extra", &[rf.position.any(), rf.orientation.any()], 100);
        fifo.push(f, eskf::Time::ZERO).unwrap();
        let reference = dense::augment(&p0, &j, &DMatrix::zeros(6, 6));
        prop_assert!(dense::max_abs_diff(&p_of(f), &reference) < TOL);

        // Marginalising a random block equals deleting its rows and columns.
        let blocks = f.state().estimated_blocks();
        let victim = blocks[which.index(blocks.len())];
        let r = f.state().error_range(victim).unwrap();
        let before = p_of(f);
        f.remove(victim).unwrap();
        let reference = dense::marginalize(&before, r.start, r.len());
        prop_assert!(dense::max_abs_diff(&p_of(f), &reference) < TOL);
        prop_assert!(!f.state().contains(victim));
    }
}
