//! Landmark initialisation: its Jacobians (checked numerically through a wrapping
//! measurement model whose residual is −l(x)), exactness against isometries, and the
//! covariance the filter's augmentation produces with it.

use crate::models_support::*;
use eskf::strategies::FilterSpec;
use eskf::{check_jacobians, Filter, LandmarkPool, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix3, Point3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rio::models::{initialize_landmark, Calibration, PointNoise, PoseBlocks, RadarExtrinsics, SphericalSigmas};

/// `r = 0 − l(x)`, so the checker's `H = −∂r/∂δ` is the initialisation's `∂l/∂δ`.
struct InitializedLandmark {
    pose: PoseBlocks,
    extrinsics: RadarExtrinsics,
    point: Vector3<f64>,
    noise: PointNoise,
}

impl MeasurementModel for InitializedLandmark {
    fn name(&self) -> &str {
        "landmark initialisation"
    }
    fn linearize(&self, state: &State) -> Result<Linearization> {
        let init = initialize_landmark(state, &self.pose, &self.extrinsics, &self.point, &self.noise)?;
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&-init.position);
        for (block, j) in &init.jacobians {
            lin.set_jacobian(*block, 0, j);
        }
        for i in 0..3 {
            lin.set_variance(i, 1.0);
        }
        Ok(lin)
    }
}

fn noise() -> PointNoise {
    PointNoise::Spherical(SphericalSigmas { range: 0.05, azimuth: 0.02, elevation: 0.04 })
}

#[test]
fn jacobians_over_random_states() {
    let strategy = (scenario(FilterSpec::default()), radar_point());
    let worst = check_all(strategy, |(s, point)| {
        let model = InitializedLandmark { pose: s.pose(), extrinsics: s.extrinsics, point, noise: noise() };
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("landmark init: largest Jacobian discrepancy {worst:.2e}");
}

#[test]
fn position_is_the_detection_mapped_by_the_isometries() {
    check_all((scenario(FilterSpec::default()), radar_point()), |(s, point)| {
        let init = initialize_landmark(s.state(), &s.pose(), &s.extrinsics, &point, &noise()).unwrap();
        let expected = (radar_in_world(s.state(), &s.pose(), &s.extrinsics) * Point3::from(point)).coords;
        prop_assert!((init.position - expected).amax() < 1e-12 * 30.0);
        Ok(None)
    });
}

/// With the pose and calibration known exactly (fixed parameters) the landmark's
/// covariance is the detection's, rotated into the world: G Σ Gᵀ with G = R_WI R_IR.
#[test]
fn augmentation_with_a_known_pose_gives_the_rotated_point_covariance() {
    let mut f = Filter::new();
    let q = UnitQuaternion::from_euler_angles(0.1, -0.2, 1.3);
    let pose = PoseBlocks {
        position: f.add_parameter("position", Vector3::new(1.0, 2.0, 3.0)).unwrap(),
        orientation: f.add_parameter("orientation", q).unwrap(),
    };
    let ext = paper_extrinsics();
    let extrinsics = RadarExtrinsics::add_to(&mut f, &ext, Calibration::Fixed).unwrap();
    let point = Vector3::new(4.0, 1.0, -0.5);
    let init = initialize_landmark(f.state(), &pose, &extrinsics, &point, &noise()).unwrap();
    let mut pool: LandmarkPool<()> = LandmarkPool::new("landmark", 4);
    let l = init.insert(&mut pool, &mut f, ()).unwrap();
    let g = (q * ext.rotation).to_rotation_matrix().into_inner();
    let expected = g * noise().covariance(&point).unwrap() * g.transpose();
    let p_ll = f.covariance_of(&[l.any()]).unwrap();
    assert!((Matrix3::from_fn(|i, j| p_ll[(i, j)]) - expected).amax() < 1e-15);
    assert_eq!(f.state().get(l).unwrap(), &init.position);
}

/// With an uncertain pose and calibration: P_ll = J P Jᵀ + G Σ Gᵀ and P_lx = J P.
#[test]
fn augmentation_carries_the_state_uncertainty() {
    let mut s = one_scenario(FilterSpec { clones: 0..1, landmarks: 0..1, ..FilterSpec::default() });
    if !s.state().is_estimated(s.extrinsics.translation).unwrap() {
        s.extrinsics = RadarExtrinsics::add_to(&mut s.filter, &paper_extrinsics(), calibration(true)).unwrap();
    }
    let point = Vector3::new(3.0, -1.0, 0.5);
    let init = initialize_landmark(s.state(), &s.pose(), &s.extrinsics, &point, &noise()).unwrap();
    let blocks: Vec<_> = init.jacobians.iter().map(|(b, _)| *b).collect();
    let p = s.filter.covariance_of(&blocks).unwrap();
    let mut j = nalgebra::DMatrix::zeros(3, 12);
    for (k, (_, jk)) in init.jacobians.iter().enumerate() {
        j.view_mut((0, 3 * k), (3, 3)).copy_from(jk);
    }
    let mut pool: LandmarkPool<()> = LandmarkPool::new("landmark", 4);
    let l = init.insert(&mut pool, &mut s.filter, ()).unwrap();
    let mut with_l = blocks.clone();
    with_l.push(l.any());
    let full = s.filter.covariance_of(&with_l).unwrap();
    let g = &init.noise_jacobian;
    let expected_ll = &j * &p * j.transpose() + g * &init.point_covariance * g.transpose();
    assert!((full.view((12, 12), (3, 3)) - expected_ll).amax() < 1e-12);
    assert!((full.view((12, 0), (3, 12)) - &j * &p).amax() < 1e-12);
}

#[test]
fn bad_detections_are_errors() {
    let s = one_scenario(FilterSpec::default());
    let nan = Vector3::new(f64::NAN, 0.0, 1.0);
    assert!(initialize_landmark(s.state(), &s.pose(), &s.extrinsics, &nan, &noise()).is_err());
    // Spherical noise needs a direction.
    assert!(initialize_landmark(s.state(), &s.pose(), &s.extrinsics, &Vector3::zeros(), &noise()).is_err());
}
