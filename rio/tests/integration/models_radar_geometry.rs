//! The shared radar geometry (models::radar_geometry): a landmark or a past point
//! predicted into the current radar frame. Its Jacobians over random states, clone sets
//! and calibrations (estimated or fixed), through the `PointInRadarFrame` model; its
//! prediction against isometry compositions; its covariance against `J P Jᵀ` built from
//! the checker's own numerical Jacobians.

use crate::models_support::*;
use eskf::strategies::FilterSpec;
use eskf::{check_jacobians, MeasurementModel};
use nalgebra::{Point3, Vector3};
use proptest::prelude::*;
use rio::models::{ObservedPoint, PointInRadarFrame, PoseBlocks, RadarGeometry};

fn spec() -> FilterSpec {
    FilterSpec { clones: 1..5, clone_capacity: 4, landmarks: 1..4, ..FilterSpec::default() }
}

fn geometry(s: &Scenario) -> RadarGeometry {
    RadarGeometry { pose: s.pose(), extrinsics: s.extrinsics }
}

/// Row `k`: a landmark, a past point of a clone, or (past the clones) of the current pose.
fn observed(s: &Scenario, k: usize, past: Vector3<f64>) -> ObservedPoint {
    let clones: Vec<_> = s.clones.iter().collect();
    match k {
        0 => ObservedPoint::Landmark(s.landmarks[0]),
        k => match clones.get(k - 1) {
            Some(c) => ObservedPoint::Past { clone: PoseBlocks::of_clone(c).unwrap(), point: past },
            None => ObservedPoint::Past { clone: s.pose(), point: past },
        },
    }
}

/// The observed point in the current radar frame, by isometries.
fn by_isometries(s: &Scenario, observed: &ObservedPoint) -> Vector3<f64> {
    let now = radar_in_world(s.state(), &s.pose(), &s.extrinsics);
    let world = match observed {
        ObservedPoint::Landmark(id) => Point3::from(*s.state().get(*id).unwrap()),
        ObservedPoint::Past { clone, point } => radar_in_world(s.state(), clone, &s.extrinsics) * Point3::from(*point),
    };
    (now.inverse() * world).coords
}

#[test]
fn jacobians_over_random_states_clones_and_landmarks() {
    let strategy = (scenario(spec()), 0usize..7, radar_point());
    let worst = check_all(strategy, |(s, k, past)| {
        let obs = observed(&s, k, past);
        prop_assume!(by_isometries(&s, &obs).norm() > 0.2);
        let model = PointInRadarFrame::new(geometry(&s), obs, Vector3::new(1.0, 0.5, -0.2), 0.05).unwrap();
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("radar geometry: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn predictions_are_the_isometry_compositions() {
    check_all((scenario(spec()), 0usize..7, radar_point()), |(s, k, past)| {
        let obs = observed(&s, k, past);
        let expected = by_isometries(&s, &obs);
        let model = PointInRadarFrame::new(geometry(&s), obs, expected, 0.05).unwrap();
        let predicted = model.predict(s.state()).unwrap();
        prop_assert!((predicted.point - expected).amax() < 1e-10 * (1.0 + expected.norm()));
        let in_imu = s.extrinsics.read(s.state()).unwrap().sensor_to_imu(&predicted.point);
        prop_assert!((predicted.in_imu - in_imu).amax() < 1e-10 * (1.0 + in_imu.norm()));
        // A measurement equal to the prediction leaves no residual.
        let lin = model.linearize(s.state()).unwrap();
        prop_assert!(lin.residual.amax() < 1e-10 * (1.0 + expected.norm()));
        Ok(None)
    });
}

#[test]
fn the_covariance_is_j_p_jt_over_the_estimated_blocks() {
    check_all((scenario(spec()), 0usize..7, radar_point()), |(mut s, k, past)| {
        let obs = observed(&s, k, past);
        prop_assume!(by_isometries(&s, &obs).norm() > 0.2);
        let model = PointInRadarFrame::new(geometry(&s), obs, Vector3::zeros(), 0.05).unwrap();
        let predicted = model.predict(s.state()).unwrap();
        let covariance = geometry(&s).covariance(&mut s.filter, &predicted).unwrap();
        // The same from the model's linearisation: H P Hᵀ over the blocks it lists.
        let lin = model.linearize(s.state()).unwrap();
        let blocks: Vec<_> = lin.jacobians.iter().map(|j| j.block).filter(|b| s.filter.sigmas(*b).is_ok()).collect();
        let p = s.filter.covariance_of(&blocks).unwrap();
        let h = nalgebra::DMatrix::from_fn(3, p.nrows(), |r, c| {
            let mut offset = 0;
            for b in &blocks {
                let j = lin.jacobian(*b).unwrap();
                if c < offset + j.ncols() {
                    return j[(r, c - offset)];
                }
                offset += j.ncols();
            }
            unreachable!()
        });
        let expected = &h * p * h.transpose();
        let scale = 1.0 + expected.amax();
        prop_assert!((covariance - expected.fixed_view::<3, 3>(0, 0)).amax() < 1e-9 * scale);
        prop_assert!((covariance - covariance.transpose()).amax() == 0.0);
        Ok(None)
    });
}
