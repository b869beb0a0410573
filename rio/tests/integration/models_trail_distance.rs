//! The trail-distance model (eqs. 3, 5): Jacobians over random states and clone sets,
//! noise-free exactness against isometry compositions, and the past point's noise.

use crate::models_support::*;
use eskf::strategies::FilterSpec;
use eskf::{check_jacobians, FilterError, MeasurementModel, Noise};
use nalgebra::{Matrix1x3, Point3, Vector3};
use proptest::prelude::*;
use rio::models::{PointNoise, PoseBlocks, SphericalSigmas, TrailDistance, TrailObservation};

fn spec() -> FilterSpec {
    FilterSpec { clones: 1..6, clone_capacity: 4, ..FilterSpec::default() }
}

fn spherical_noise() -> PointNoise {
    PointNoise::Spherical(SphericalSigmas { range: 0.05, azimuth: 0.02, elevation: 0.04 })
}

/// Observations of random past points; `clone_choice` picks a clone per row, or the
/// current pose itself when it is past the end (the Jacobians of shared blocks add up).
fn observations(s: &Scenario, rows: &[(usize, Vector3<f64>, f64)]) -> Vec<TrailObservation> {
    let clones: Vec<_> = s.clones.iter().collect();
    // Every row its own detection (independent range errors).
    rows.iter()
        .enumerate()
        .map(|(i, (k, past, range))| {
            let obs = match clones.get(*k) {
                Some(c) => TrailObservation::new(c, *past, *range).unwrap(),
                None => TrailObservation { clone: s.pose(), past_point: *past, range: *range, detection: 0 },
            };
            obs.of_detection(i)
        })
        .collect()
}

/// The past point seen from the current radar, by isometries.
fn current_point(s: &Scenario, obs: &TrailObservation) -> Vector3<f64> {
    let past = radar_in_world(s.state(), &obs.clone, &s.extrinsics);
    let now = radar_in_world(s.state(), &s.pose(), &s.extrinsics);
    (now.inverse() * past * Point3::from(obs.past_point)).coords
}

#[test]
fn jacobians_over_random_states_and_clone_sets() {
    let strategy =
        (scenario(spec()), proptest::collection::vec((0usize..6, radar_point(), 0.3..10.0f64), 1..8), any::<bool>());
    let worst = check_all(strategy, |(s, rows, spherical)| {
        let obs = observations(&s, &rows);
        // Keep predicted points away from the sensor, where 1/|p| makes differences inaccurate.
        prop_assume!(obs.iter().all(|o| current_point(&s, o).norm() > 0.2));
        let noise = if spherical { spherical_noise() } else { PointNoise::Isotropic { sigma: 0.05 } };
        let model = TrailDistance::new(s.pose(), s.extrinsics, obs, 0.05, noise).unwrap();
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("trail distance: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn noise_free_ranges_are_exact() {
    let strategy = (scenario(spec()), proptest::collection::vec((0usize..5, radar_point()), 1..8));
    check_all(strategy, |(s, rows)| {
        let rows: Vec<_> = rows.into_iter().map(|(k, p)| (k, p, 0.0)).collect();
        let mut obs = observations(&s, &rows);
        for o in &mut obs {
            o.range = current_point(&s, o).norm();
        }
        prop_assume!(obs.iter().all(|o| o.range > 0.01));
        let model = TrailDistance::new(s.pose(), s.extrinsics, obs, 0.05, spherical_noise()).unwrap();
        let lin = model.linearize(s.state()).unwrap();
        prop_assert!(lin.residual.amax() < 1e-12 * 30.0, "residual {}", lin.residual);
        Ok(None)
    });
}

/// The row variance is σ_range² + J_p Σ_p J_pᵀ with J_p = ∂h/∂r_p, here by central
/// differences of the predicted range in the past point.
#[test]
fn past_point_noise_enters_through_its_jacobian() {
    let strategy = (scenario(spec()), radar_point(), any::<bool>());
    check_all(strategy, |(s, past, spherical)| {
        let mut obs = observations(&s, &[(0, past, 1.0)])[0];
        prop_assume!(current_point(&s, &obs).norm() > 0.2);
        let noise = if spherical { spherical_noise() } else { PointNoise::Isotropic { sigma: 0.05 } };
        let sigma_range = 0.03;
        let lin = TrailDistance::new(s.pose(), s.extrinsics, vec![obs], sigma_range, noise)
            .unwrap()
            .linearize(s.state())
            .unwrap();
        let Noise::Diagonal(variance) = &lin.noise else { panic!("per-row noise is diagonal") };
        let h = 1e-6;
        let mut j = Matrix1x3::zeros();
        for k in 0..3 {
            obs.past_point[k] += h;
            let plus = current_point(&s, &obs).norm();
            obs.past_point[k] -= 2.0 * h;
            let minus = current_point(&s, &obs).norm();
            obs.past_point[k] += h;
            j[k] = (plus - minus) / (2.0 * h);
        }
        let expected = sigma_range.powi(2) + (j * noise.covariance(&past).unwrap() * j.transpose())[(0, 0)];
        prop_assert!((variance[0] - expected).abs() < 1e-8, "variance {} vs {}", variance[0], expected);
        prop_assert!(variance[0] > sigma_range.powi(2));
        Ok(None)
    });
}

#[test]
fn a_point_at_the_current_radar_is_an_error() {
    let s = one_scenario(spec());
    // A past point mapped exactly onto the current radar origin.
    let clone = PoseBlocks::of_clone(s.clones.newest().unwrap()).unwrap();
    let now = radar_in_world(s.state(), &s.pose(), &s.extrinsics);
    let past = radar_in_world(s.state(), &clone, &s.extrinsics);
    let origin_in_past = (past.inverse() * now * Point3::origin()).coords;
    let obs = TrailObservation { clone, past_point: origin_in_past, range: 1.0, detection: 0 };
    let model =
        TrailDistance::new(s.pose(), s.extrinsics, vec![obs], 0.05, PointNoise::Isotropic { sigma: 0.05 }).unwrap();
    let err = model.linearize(s.state()).unwrap_err();
    assert!(matches!(err, FilterError::Model { .. }), "{err}");
    let bad = TrailObservation { range: f64::NAN, ..obs };
    assert!(TrailDistance::new(s.pose(), s.extrinsics, vec![bad], 0.05, PointNoise::Isotropic { sigma: 0.05 }).is_err());
}

/// Through the filter: noise-free trail ranges are all accepted and leave the state
/// where it is, with calibration estimated or fixed; an empty batch applies nothing.
#[test]
fn noise_free_update_through_the_filter() {
    for seed_spec in [spec(), FilterSpec { clones: 3..4, ..spec() }] {
        let mut s = one_scenario(seed_spec);
        let rows: Vec<_> =
            (0..6).map(|k| (k % s.clones.len(), spherical(2.0 + k as f64, 0.3 * k as f64 - 0.8, 0.1), 0.0)).collect();
        let mut obs = observations(&s, &rows);
        for o in &mut obs {
            o.range = current_point(&s, o).norm();
        }
        let before = s.state().clone();
        let model = TrailDistance::new(s.pose(), s.extrinsics, obs, 0.05, spherical_noise()).unwrap();
        let report = s.filter.update(&model).unwrap();
        assert_eq!(report.accepted_groups(), 6);
        let moved = s.state().boxminus(&before).unwrap();
        assert!(moved.iter().all(|d| d.abs() < 1e-9), "{moved:?}");
        let empty = TrailDistance::new(s.pose(), s.extrinsics, Vec::new(), 0.05, spherical_noise()).unwrap();
        let lin = empty.linearize(s.state()).unwrap();
        assert_eq!(lin.rows(), 0);
        assert!(!s.filter.update(&empty).unwrap().applied);
    }
}

/// Rows that use one detection share its range error: the noise block has σ_d² off the
/// diagonal, and the rows form one gating group.
#[test]
fn rows_of_one_detection_share_their_range_noise() {
    let s = one_scenario(spec());
    let clones: Vec<_> = s.clones.iter().collect();
    let past = Vector3::new(3.0, 0.5, -0.2);
    let obs: Vec<TrailObservation> = (0..3)
        .map(|i| {
            TrailObservation::new(clones[i % clones.len()], past, 3.0).unwrap().of_detection(if i < 2 { 7 } else { 8 })
        })
        .collect();
    let model = TrailDistance::new(s.pose(), s.extrinsics, obs, 0.05, PointNoise::Isotropic { sigma: 0.05 }).unwrap();
    let lin = model.linearize(s.state()).unwrap();
    assert_eq!(lin.groups, vec![2, 1]);
    let r = lin.noise.to_matrix();
    assert!((r[(0, 1)] - 0.0025).abs() < 1e-15 && r[(0, 2)] == 0.0 && r[(1, 2)] == 0.0);
    assert!(r[(0, 0)] > 0.0025 && r[(2, 2)] > 0.0025);
}
