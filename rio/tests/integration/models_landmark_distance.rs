//! The landmark-distance model (eqs. 4, 6): Jacobians over random states and
//! landmarks, and noise-free exactness against isometry compositions.

use crate::models_support::*;
use eskf::strategies::{vector3, FilterSpec};
use eskf::{check_jacobians, FilterError, MeasurementModel};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use rio::models::{LandmarkDistance, LandmarkObservation};

fn spec() -> FilterSpec {
    FilterSpec { landmarks: 1..5, ..FilterSpec::default() }
}

fn landmark_in_radar(s: &Scenario, l: &Vector3<f64>) -> Vector3<f64> {
    (radar_in_world(s.state(), &s.pose(), &s.extrinsics).inverse() * Point3::from(*l)).coords
}

#[test]
fn jacobians_over_random_states() {
    let strategy = (scenario(spec()), proptest::collection::vec((0usize..4, 0.3..10.0f64), 1..6), vector3(0.5));
    let worst = check_all(strategy, |(mut s, rows, shift)| {
        // Also move the pose so that landmarks are seen from somewhere else than their origin.
        let p = *s.state().get(s.imu.position).unwrap() + shift;
        s.filter.state_mut().set(s.imu.position, p).unwrap();
        let obs: Vec<_> = rows
            .iter()
            .map(|(k, d)| LandmarkObservation { landmark: s.landmarks[k % s.landmarks.len()], range: *d })
            .collect();
        prop_assume!(obs.iter().all(|o| landmark_in_radar(&s, s.state().get(o.landmark).unwrap()).norm() > 0.2));
        let model = LandmarkDistance::new(s.pose(), s.extrinsics, obs, 0.05).unwrap();
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("landmark distance: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn noise_free_ranges_are_exact() {
    let strategy = scenario(spec());
    check_all(strategy, |s| {
        let obs: Vec<_> = s
            .landmarks
            .iter()
            .map(|&landmark| LandmarkObservation {
                landmark,
                range: landmark_in_radar(&s, s.state().get(landmark).unwrap()).norm(),
            })
            .collect();
        prop_assume!(obs.iter().all(|o| o.range > 0.01));
        let lin = LandmarkDistance::new(s.pose(), s.extrinsics, obs, 0.05).unwrap().linearize(s.state()).unwrap();
        prop_assert!(lin.residual.amax() < 1e-12 * 30.0, "residual {}", lin.residual);
        Ok(None)
    });
}

#[test]
fn bad_input_is_an_error() {
    let mut s = one_scenario(spec());
    let landmark = s.landmarks[0];
    assert!(LandmarkDistance::new(
        s.pose(),
        s.extrinsics,
        vec![LandmarkObservation { landmark, range: f64::NAN }],
        0.05
    )
    .is_err());
    assert!(LandmarkDistance::new(s.pose(), s.extrinsics, vec![LandmarkObservation { landmark, range: 1.0 }], -1.0)
        .is_err());
    // The landmark at the radar origin: no direction.
    let origin = radar_in_world(s.state(), &s.pose(), &s.extrinsics).translation.vector;
    s.filter.state_mut().set(landmark, origin).unwrap();
    let model = LandmarkDistance::new(s.pose(), s.extrinsics, vec![LandmarkObservation { landmark, range: 1.0 }], 0.05)
        .unwrap();
    assert!(matches!(model.linearize(s.state()).unwrap_err(), FilterError::Model { .. }));
    // A removed landmark: a stale handle, not a panic.
    let mut f = s.filter.clone();
    f.remove(landmark).unwrap();
    assert!(matches!(model.linearize(f.state()).unwrap_err(), FilterError::StaleHandle(_)));
}
