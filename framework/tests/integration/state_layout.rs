//! Handles, offsets, clone FIFOs and landmark pools stay consistent as blocks come and go.

use eskf::{BlockKind, CloneFifo, Filter, FilterError, LandmarkPool, Time};
use nalgebra::{DMatrix, UnitQuaternion, Vector3};

#[test]
fn offsets_follow_removals_and_stale_handles_fail() {
    let mut f = Filter::new();
    let a = f.add_block("a", Vector3::new(1.0, 2.0, 3.0), &[1.0; 3]).unwrap();
    let b = f.add_block("b", UnitQuaternion::identity(), &[0.1; 3]).unwrap();
    let c = f.add_block("c", 5.0f64, &[2.0]).unwrap();
    assert_eq!(f.state().range(c).unwrap(), Some(6..7));
    f.remove(b).unwrap();
    assert_eq!(f.state().dim(), 4);
    assert_eq!(f.state().range(c).unwrap(), Some(3..4));
    assert_eq!(f.sigmas(c).unwrap(), vec![2.0]);
    assert!(matches!(f.state().get(b), Err(FilterError::StaleHandle(_))));
    // The freed slot is reused by a new block; the old handle still fails.
    let d = f.add_block("d", UnitQuaternion::identity(), &[0.1; 3]).unwrap();
    assert!(f.state().get(d).is_ok());
    assert!(f.state().get(b).is_err());
    assert!(f.remove(b).is_err());
    // A typed handle used with the wrong type is an error, not a reinterpretation.
    let wrong = a.any().typed::<f64>();
    assert!(matches!(f.state().get(wrong), Err(FilterError::TypeMismatch { .. })));
}

#[test]
fn parameters_can_be_switched_in_and_out_of_the_error_state() {
    let mut f = Filter::new();
    let p = f.add_block("p", Vector3::zeros(), &[1.0; 3]).unwrap();
    let calib = f.add_parameter("calib", Vector3::new(0.1, 0.0, 0.0)).unwrap();
    assert_eq!(f.state().dim(), 3);
    assert_eq!(f.state().range(calib).unwrap(), None);
    f.start_estimating(calib, &DMatrix::identity(3, 3)).unwrap();
    assert_eq!(f.state().range(calib).unwrap(), Some(3..6));
    assert!(f.start_estimating(calib, &DMatrix::identity(3, 3)).is_err());
    f.stop_estimating(p).unwrap();
    assert_eq!(f.state().range(calib).unwrap(), Some(0..3));
    assert_eq!(f.state().get(p).unwrap(), &Vector3::zeros(), "value kept");
}

#[test]
fn clone_fifo_copies_cross_covariances_and_marginalises_the_oldest() {
    let mut f = Filter::new();
    let p = f.add_parameter("position", Vector3::zeros()).unwrap();
    let q = f.add_parameter("orientation", UnitQuaternion::identity()).unwrap();
    let calibration = f.add_parameter("calibration", Vector3::zeros()).unwrap();
    // Position and calibration correlated.
    let mut prior = DMatrix::<f64>::identity(9, 9);
    prior.view_mut((3, 3), (3, 3)).fill_diagonal(0.01);
    prior.view_mut((6, 6), (3, 3)).fill_diagonal(0.04);
    (prior[(0, 6)], prior[(6, 0)]) = (0.1, 0.1);
    f.start_estimating_jointly(&[p.any(), q.any(), calibration.any()], &prior).unwrap();

    let mut fifo = CloneFifo::new("pose", &[p.any(), q.any()], 3);
    for i in 0..5 {
        let entry = fifo.push(&mut f, Time::from_nanos(i)).unwrap().clone();
        assert_eq!(f.state().kind(entry.blocks[0]).unwrap(), BlockKind::Clone);
        let cp = f.state().error_range(entry.blocks[0]).unwrap();
        let cov = f.covariance().matrix();
        // The clone's cross-covariance with calibration equals the source's.
        assert_eq!(cov[(cp.start, 6)], cov[(0, 6)]);
        assert_eq!(cov[(cp.start, 0)], cov[(0, 0)]);
    }
    assert_eq!(fifo.len(), 3);
    assert_eq!(fifo.oldest().unwrap().seq, 2);
    assert_eq!(f.state().dim(), 9 + 3 * 6);
    assert!(fifo.by_seq(1).is_none());
    assert_eq!(fifo.by_seq(3).unwrap().stamp, Time::from_nanos(3));
    fifo.validate(&f).unwrap();
    fifo.clear(&mut f).unwrap();
    assert_eq!(f.state().dim(), 9);
}

#[test]
fn landmark_pool_is_bounded_and_marginalises() {
    let mut f = Filter::new();
    let p = f.add_block("position", Vector3::zeros(), &[1.0; 3]).unwrap();
    let mut pool: LandmarkPool<u32> = LandmarkPool::new("landmark", 2);
    let j = DMatrix::identity(3, 3);
    let r = DMatrix::identity(3, 3) * 0.04;
    let l0 = pool.insert(&mut f, Vector3::new(1.0, 0.0, 0.0), &[(p.any(), j.clone())], Some((&j, &r)), 7).unwrap();
    pool.insert(&mut f, Vector3::new(0.0, 1.0, 0.0), &[(p.any(), j.clone())], Some((&j, &r)), 8).unwrap();
    let full = pool.insert(&mut f, Vector3::zeros(), &[(p.any(), j.clone())], Some((&j, &r)), 9);
    assert!(matches!(full, Err(FilterError::PoolFull { capacity: 2, .. })));
    // Landmark variance = position variance + measurement noise; correlated with position.
    let cov = f.covariance_of(&[p.any(), l0.any()]).unwrap();
    assert!((cov[(3, 3)] - 1.04).abs() < 1e-12 && (cov[(0, 3)] - 1.0).abs() < 1e-12);
    assert_eq!(pool.remove(&mut f, l0).unwrap(), 7);
    assert_eq!(pool.retain(&mut f, |_, seen| *seen > 8).unwrap(), 1);
    assert!(pool.is_empty());
    assert_eq!(f.state().dim(), 3);
}

#[test]
fn bad_priors_and_values_are_errors() {
    let mut f = Filter::new();
    assert!(f.add_block("nan", Vector3::new(f64::NAN, 0.0, 0.0), &[1.0; 3]).is_err());
    assert!(f.add_block("short", Vector3::zeros(), &[1.0; 2]).is_err());
    let not_psd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    assert!(f.add_block_with_covariance("bad", nalgebra::Vector2::zeros(), &not_psd).is_err());
    assert_eq!(f.state().dim(), 0);
}

#[test]
fn clones_at_an_estimated_offset_carry_its_covariance() {
    let mut f = Filter::new();
    let p = f.add_block("position", Vector3::zeros(), &[1.0, 2.0, 3.0]).unwrap();
    let q = f.add_block("orientation", UnitQuaternion::identity(), &[0.1; 3]).unwrap();
    let tau = f.add_block("offset", 0.0f64, &[0.05]).unwrap();
    let (v, w) = (Vector3::new(0.5, -1.0, 0.25), Vector3::new(0.0, 0.2, -0.4));
    let rates =
        [nalgebra::DVector::from_column_slice(v.as_slice()), nalgebra::DVector::from_column_slice(w.as_slice())];
    let mut fifo = CloneFifo::new("pose", &[p.any(), q.any()], 3);
    let entry = fifo.push_at_offset(&mut f, Time::from_nanos(0), tau, &rates).unwrap().clone();

    // J = [I | ṡ] over (position, orientation, offset): P_cc = J P Jᵀ, P_c,τ = ṡ P_ττ.
    let all = [p.any(), q.any(), tau.any()];
    let prior = f.covariance_of(&all).unwrap();
    let mut j = DMatrix::<f64>::zeros(6, 7);
    j.view_mut((0, 0), (6, 6)).fill_with_identity();
    j.view_mut((0, 6), (3, 1)).copy_from(&v);
    j.view_mut((3, 6), (3, 1)).copy_from(&w);
    let expected = &j * &prior * j.transpose();
    let clone = f.covariance_of(&entry.blocks).unwrap();
    assert!((&clone - &expected).abs().max() < 1e-15, "clone covariance {clone} != {expected}");
    let cross = f.covariance_of(&[entry.blocks[0], tau.any()]).unwrap();
    assert!((cross[(0, 3)] - v.x * 0.05f64.powi(2)).abs() < 1e-15);

    // An offset that is not estimated gives an exact copy.
    f.stop_estimating(tau).unwrap();
    let entry = fifo.push_at_offset(&mut f, Time::from_nanos(1), tau, &rates).unwrap().clone();
    let copy = f.covariance_of(&[entry.blocks[0], entry.blocks[1]]).unwrap();
    assert_eq!(copy, f.covariance_of(&[p.any(), q.any()]).unwrap());
    // A rate of the wrong size is an error naming its source.
    f.start_estimating(tau, &DMatrix::identity(1, 1)).unwrap();
    let short = [rates[0].rows(0, 2).into_owned(), rates[1].clone()];
    let err = fifo.push_at_offset(&mut f, Time::from_nanos(2), tau, &short).unwrap_err();
    assert!(err.to_string().contains("position"), "{err}");
}
