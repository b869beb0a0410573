//! Sparse-aware covariance operations against dense references, at RIO sizes:
//! 15 IMU + 6 calibration + 7 clones x 6 + L landmarks x 3.
//!
//! cargo bench -p manifold-eskf --bench covariance

use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion};
use eskf::{AnyBlockId, CloneFifo, Filter, Gating, LandmarkPool, Linearization, Time};
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve::solve_lower_triangular_in_place;
use faer::{Accum, Mat, Par, Side};
use nalgebra::{DMatrix, UnitQuaternion, Vector3};
use std::hint::black_box;

struct Setup {
    filter: Filter,
    imu: Vec<AnyBlockId>,
    doppler_blocks: Vec<AnyBlockId>,
}

fn pseudo(i: usize, j: usize) -> f64 {
    (((i * 7919 + j * 104_729) % 1000) as f64 / 1000.0 - 0.5) * 0.2
}

fn rio_sized(landmarks: usize) -> Setup {
    let mut f = Filter::new();
    let p = f.add_parameter("p", Vector3::zeros()).unwrap();
    let q = f.add_parameter("q", UnitQuaternion::identity()).unwrap();
    let v = f.add_parameter("v", Vector3::zeros()).unwrap();
    let ba = f.add_parameter("ba", Vector3::zeros()).unwrap();
    let bg = f.add_parameter("bg", Vector3::zeros()).unwrap();
    let tp = f.add_parameter("t_IR", Vector3::zeros()).unwrap();
    let tq = f.add_parameter("q_IR", UnitQuaternion::identity()).unwrap();
    // A dense prior, Φ Φᵀ + I: every block correlated with every other.
    let n = 21;
    let phi = DMatrix::from_fn(n, n, |i, j| if i == j { 1.0 } else { pseudo(i, j) });
    let prior = &phi * phi.transpose() + DMatrix::identity(n, n);
    let blocks = [p.any(), q.any(), v.any(), ba.any(), bg.any(), tp.any(), tq.any()];
    f.start_estimating_jointly(&blocks, &prior).unwrap();
    let mut fifo = CloneFifo::new("clone", &[p.any(), q.any()], 7);
    for i in 0..7 {
        fifo.push(&mut f, Time::from_nanos(i)).unwrap();
    }
    let mut pool: LandmarkPool = LandmarkPool::new("lm", landmarks.max(1));
    let j = DMatrix::identity(3, 3);
    for i in 0..landmarks {
        pool.insert(&mut f, Vector3::new(i as f64, 1.0, 0.0), &[(p.any(), j.clone())], Some((&j, &(&j * 0.01))), ())
            .unwrap();
    }
    Setup {
        filter: f,
        imu: vec![p.any(), q.any(), v.any(), ba.any(), bg.any()],
        doppler_blocks: vec![v.any(), q.any(), bg.any(), tp.any(), tq.any()],
    }
}

fn bench_propagation(c: &mut Criterion) {
    let mut g = c.benchmark_group("propagate_15_of_n");
    for landmarks in [0usize, 25, 50] {
        let s = rio_sized(landmarks);
        let n = s.filter.state().dim();
        let k = 15;
        let phi_k = Mat::from_fn(k, k, |i, j| if i == j { 1.0 } else { 0.01 * pseudo(i, j) });
        let q_k = Mat::<f64>::identity(k, k) * 1e-6;
        let index: Vec<usize> = (0..k).collect();
        let _ = &s.imu;
        g.bench_with_input(BenchmarkId::new("sparse_deferred", n), &n, |b, _| {
            let mut cov = s.filter.clone().covariance().to_owned();
            b.iter(|| cov.propagate(black_box(&index), phi_k.as_ref(), q_k.as_ref()).unwrap());
        });
        g.bench_with_input(BenchmarkId::new("sparse_with_flush", n), &n, |b, _| {
            let mut cov = s.filter.clone().covariance().to_owned();
            b.iter(|| {
                cov.propagate(black_box(&index), phi_k.as_ref(), q_k.as_ref()).unwrap();
                cov.flush();
            });
        });
        g.bench_with_input(BenchmarkId::new("dense", n), &n, |b, _| {
            let mut p = s.filter.clone().covariance().matrix().to_owned();
            let mut phi = Mat::<f64>::identity(n, n);
            phi.as_mut().submatrix_mut(0, 0, k, k).copy_from(phi_k.as_ref());
            let mut qn = Mat::<f64>::zeros(n, n);
            qn.as_mut().submatrix_mut(0, 0, k, k).copy_from(q_k.as_ref());
            let mut tmp = Mat::<f64>::zeros(n, n);
            b.iter(|| {
                matmul(tmp.as_mut(), Accum::Replace, phi.as_ref(), p.as_ref(), 1.0, Par::Seq);
                p.copy_from(qn.as_ref());
                matmul(p.as_mut(), Accum::Add, tmp.as_ref(), phi.transpose(), 1.0, Par::Seq);
                black_box(&p);
            });
        });
    }
    g.finish();
}

fn linearization(s: &Setup, rows: usize) -> Linearization {
    let mut lin = Linearization::new(rows);
    for (bi, b) in s.doppler_blocks.iter().enumerate() {
        let h = DMatrix::from_fn(rows, 3, |i, j| pseudo(i + bi, j + 3 * bi) + if i % 3 == j { 1.0 } else { 0.0 });
        lin.set_jacobian(*b, 0, &h);
    }
    for i in 0..rows {
        lin.residual[i] = 1e-3 * pseudo(i, 1);
        lin.set_variance(i, 0.01);
    }
    lin
}

/// The textbook update on full-width matrices, in faer: P Hᵀ over all n columns.
fn dense_update(p: &mut Mat<f64>, h: &Mat<f64>, r: &Mat<f64>, noise: &Mat<f64>) -> Mat<f64> {
    let (n, m) = (p.nrows(), h.nrows());
    let mut pht = Mat::<f64>::zeros(n, m);
    matmul(pht.as_mut(), Accum::Replace, p.as_ref(), h.transpose(), 1.0, Par::Seq);
    let mut s = noise.clone();
    matmul(s.as_mut(), Accum::Add, h.as_ref(), pht.as_ref(), 1.0, Par::Seq);
    let l = s.llt(Side::Lower).unwrap().L().to_owned();
    let mut x = pht.transpose().to_owned();
    solve_lower_triangular_in_place(l.as_ref(), x.as_mut(), Par::Seq);
    let mut y = r.clone();
    solve_lower_triangular_in_place(l.as_ref(), y.as_mut(), Par::Seq);
    let mut dx = Mat::<f64>::zeros(n, 1);
    matmul(dx.as_mut(), Accum::Replace, x.transpose(), y.as_ref(), 1.0, Par::Seq);
    matmul(p.as_mut(), Accum::Add, x.transpose(), x.as_ref(), -1.0, Par::Seq);
    dx
}

/// The textbook Joseph form on full matrices, in faer: K = P Hᵀ S⁻¹, P ← (I − K H) P (I − K H)ᵀ + K R Kᵀ.
fn dense_joseph(p: &mut Mat<f64>, h: &Mat<f64>, noise: &Mat<f64>) {
    let (n, m) = (p.nrows(), h.nrows());
    let mut pht = Mat::<f64>::zeros(n, m);
    matmul(pht.as_mut(), Accum::Replace, p.as_ref(), h.transpose(), 1.0, Par::Seq);
    let mut s = noise.clone();
    matmul(s.as_mut(), Accum::Add, h.as_ref(), pht.as_ref(), 1.0, Par::Seq);
    let llt = s.llt(Side::Lower).unwrap();
    // Kᵀ = S⁻¹ (P Hᵀ)ᵀ
    let mut kt = pht.transpose().to_owned();
    faer::linalg::solvers::Solve::solve_in_place(&llt, kt.as_mut());
    let mut a = Mat::<f64>::identity(n, n);
    matmul(a.as_mut(), Accum::Add, kt.transpose(), h.as_ref(), -1.0, Par::Seq);
    let mut ap = Mat::<f64>::zeros(n, n);
    matmul(ap.as_mut(), Accum::Replace, a.as_ref(), p.as_ref(), 1.0, Par::Seq);
    let mut kr = Mat::<f64>::zeros(n, m);
    matmul(kr.as_mut(), Accum::Replace, kt.transpose(), noise.as_ref(), 1.0, Par::Seq);
    matmul(p.as_mut(), Accum::Replace, kr.as_ref(), kt.as_ref(), 1.0, Par::Seq);
    matmul(p.as_mut(), Accum::Add, ap.as_ref(), a.transpose(), 1.0, Par::Seq);
}

/// The filter with the unobservable directions of inertial odometry (global position
/// and yaw) on its positions, orientations and landmarks, so every update is constrained.
fn with_gauge(f: &Filter) -> Filter {
    let mut f = f.clone();
    let z = Vector3::z();
    let rows: Vec<(AnyBlockId, DMatrix<f64>)> = f
        .state()
        .blocks()
        .iter()
        .filter(|b| b.offset.is_some() && !b.name.contains("_IR") && !["v", "ba", "bg"].contains(&b.name.as_str()))
        .map(|b| {
            let mut n = DMatrix::zeros(3, 4);
            if b.type_name.contains("Quaternion") {
                let q: UnitQuaternion<f64> = *f.state().get(b.id.typed()).unwrap();
                n.view_mut((0, 3), (3, 1)).copy_from(&(q.inverse() * z));
            } else {
                let p: Vector3<f64> = *f.state().get(b.id.typed()).unwrap();
                n.view_mut((0, 0), (3, 3)).fill_with_identity();
                n.view_mut((0, 3), (3, 1)).copy_from(&-p.cross(&z));
            }
            (b.id, n)
        })
        .collect();
    f.set_unobservable_directions(&rows).unwrap();
    f
}

fn bench_update(c: &mut Criterion) {
    let mut g = c.benchmark_group("update_15_cols");
    for (landmarks, rows) in [(25usize, 10usize), (25, 50), (25, 200), (50, 50)] {
        let s = rio_sized(landmarks);
        let n = s.filter.state().dim();
        let lin = linearization(&s, rows);
        let label = format!("n{n}_m{rows}");
        let mut no_reset = s.filter.clone();
        *no_reset.options_mut() = eskf::FilterOptions { reset_jacobian: false, ..Default::default() };
        g.bench_function(BenchmarkId::new("sparse_no_reset", &label), |b| {
            b.iter_batched(
                || no_reset.clone(),
                |mut f| f.apply("bench", &lin, Gating::Off).unwrap(),
                BatchSize::SmallInput,
            )
        });
        g.bench_function(BenchmarkId::new("sparse", &label), |b| {
            b.iter_batched(
                || s.filter.clone(),
                |mut f| f.apply("bench", &lin, Gating::Off).unwrap(),
                BatchSize::SmallInput,
            )
        });
        // The observability-constrained update, k = 4 (global position and yaw).
        let constrained = with_gauge(&s.filter);
        g.bench_function(BenchmarkId::new("sparse_constrained", &label), |b| {
            b.iter_batched(
                || constrained.clone(),
                |mut f| f.apply("bench", &lin, Gating::Off).unwrap(),
                BatchSize::SmallInput,
            )
        });
        // Dense: the same update with H widened to all n columns.
        let mut hfull = Mat::<f64>::zeros(rows, n);
        for bj in &lin.jacobians {
            let range = s.filter.state().error_range(bj.block).unwrap();
            for (c, col) in range.enumerate() {
                for r in 0..rows {
                    hfull[(r, col)] = bj.h[(r, c)];
                }
            }
        }
        let r = Mat::from_fn(rows, 1, |i, _| lin.residual[i]);
        let noise = Mat::from_fn(rows, rows, |i, j| if i == j { 0.01 } else { 0.0 });
        let p0 = s.filter.clone().covariance().matrix().to_owned();
        g.bench_function(BenchmarkId::new("dense", &label), |b| {
            b.iter_batched(|| p0.clone(), |mut p| dense_update(&mut p, &hfull, &r, &noise), BatchSize::SmallInput)
        });
        g.bench_function(BenchmarkId::new("dense_joseph", &label), |b| {
            b.iter_batched(|| p0.clone(), |mut p| dense_joseph(&mut p, &hfull, &noise), BatchSize::SmallInput)
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = bench_propagation, bench_update
}
criterion_main!(benches);
