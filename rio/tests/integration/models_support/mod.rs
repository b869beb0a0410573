//! Shared strategies and scenario builders of the radar model tests.
#![allow(dead_code)] // each test binary uses part of it

use eskf::strategies::{random_filter, unit_quaternion, vector3, FilterSpec, RandomFilter};
use eskf::{BlockId, CheckOptions, CheckReport, CloneFifo, Filter, So3, State};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use rio::models::{Calibration, PoseBlocks, RadarExtrinsics};
use sensors::imu::ImuBlocks;
use sensors::Extrinsics;
use std::cell::Cell;

/// Cases per property: modest in CI.
pub fn cases() -> u32 {
    if std::env::var("CI").is_ok() {
        64
    } else {
        512
    }
}

/// The paper's calibration: [0.075, -0.01, -0.04] m, radar pitched 45 degrees down
/// (a positive rotation about the IMU y axis turns the boresight x towards −z).
pub fn paper_extrinsics() -> Extrinsics {
    Extrinsics {
        translation: Vector3::new(0.075, -0.01, -0.04),
        rotation: UnitQuaternion::from_scaled_axis(Vector3::y() * std::f64::consts::FRAC_PI_4),
    }
}

/// The paper's extrinsics, small random ones, and large random ones (2 m, any rotation).
pub fn extrinsics() -> impl Strategy<Value = Extrinsics> {
    prop_oneof![
        Just(paper_extrinsics()),
        (vector3(0.2), vector3(0.3)).prop_map(|(t, w)| Extrinsics {
            translation: t,
            rotation: paper_extrinsics().rotation * UnitQuaternion::from_scaled_axis(w),
        }),
        (vector3(2.0), unit_quaternion()).prop_map(|(translation, rotation)| Extrinsics { translation, rotation }),
    ]
}

/// A detection in a radar-like field of view: 0.3–10 m, ±60° azimuth, ±35° elevation.
pub fn radar_point() -> impl Strategy<Value = Vector3<f64>> {
    (0.3..10.0f64, -1.05..1.05f64, -0.6..0.6f64).prop_map(|(range, az, el)| spherical(range, az, el))
}

pub fn spherical(range: f64, azimuth: f64, elevation: f64) -> Vector3<f64> {
    Vector3::new(elevation.cos() * azimuth.cos(), elevation.cos() * azimuth.sin(), elevation.sin()) * range
}

pub fn calibration(estimated: bool) -> Calibration {
    if estimated {
        Calibration::Estimated { translation_sigma: 0.05, rotation_sigma: 0.05 }
    } else {
        Calibration::Fixed
    }
}

/// A random filter (random pose, extra blocks, parameters, clones and landmarks, dense
/// covariance) completed with the IMU velocity and biases and the radar extrinsics.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub filter: Filter,
    pub imu: ImuBlocks,
    pub extrinsics: RadarExtrinsics,
    pub clones: CloneFifo,
    pub landmarks: Vec<BlockId<Vector3<f64>>>,
}

impl Scenario {
    pub fn pose(&self) -> PoseBlocks {
        PoseBlocks::of_imu(&self.imu)
    }
    pub fn state(&self) -> &State {
        self.filter.state()
    }
}

pub fn scenario(spec: FilterSpec) -> impl Strategy<Value = Scenario> {
    (random_filter(spec), vector3(5.0), vector3(0.5), vector3(0.05), extrinsics(), any::<bool>()).prop_map(
        |(rf, v, b_a, b_g, ext, estimated)| {
            let RandomFilter { mut filter, position, orientation, clones, landmarks, .. } = rf;
            let imu = ImuBlocks {
                position,
                orientation,
                velocity: filter.add_block("velocity", v, &[0.5; 3]).unwrap(),
                accel_bias: filter.add_block("accel_bias", b_a, &[0.1; 3]).unwrap(),
                gyro_bias: filter.add_block("gyro_bias", b_g, &[0.01; 3]).unwrap(),
            };
            let extrinsics = RadarExtrinsics::add_to(&mut filter, &ext, calibration(estimated)).unwrap();
            let landmarks = landmarks.ids();
            Scenario { filter, imu, extrinsics, clones, landmarks }
        },
    )
}

/// `T_WR = T_WI T_IR` of a pose, built with nalgebra isometries (independent of the models).
pub fn radar_in_world(state: &State, pose: &PoseBlocks, ext: &RadarExtrinsics) -> Isometry3<f64> {
    let t_wi =
        Isometry3::from_parts(Translation3::from(*state.get(pose.position).unwrap()), pose_rotation(state, pose));
    let e = ext.read(state).unwrap();
    t_wi * e.isometry()
}

fn pose_rotation(state: &State, pose: &PoseBlocks) -> So3 {
    *state.get(pose.orientation).unwrap()
}

/// Runs `check_jacobians` (undeclared blocks included) on each case and returns the
/// largest analytic-vs-numeric discrepancy seen.
pub fn check_all<S: Strategy>(
    strategy: S,
    check: impl Fn(S::Value) -> Result<Option<CheckReport>, TestCaseError>,
) -> f64 {
    let worst = Cell::new(0.0f64);
    let mut runner = TestRunner::new(Config { cases: cases(), failure_persistence: None, ..Config::default() });
    let result = runner.run(&strategy, |value| {
        if let Some(report) = check(value)? {
            let w = report.max_error.iter().map(|(_, e)| *e).fold(0.0, f64::max);
            worst.set(worst.get().max(w));
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    worst.get()
}

pub fn options() -> CheckOptions {
    CheckOptions { check_undeclared: true, ..CheckOptions::default() }
}

/// One deterministic scenario, for example-based tests.
pub fn one_scenario(spec: FilterSpec) -> Scenario {
    use proptest::strategy::ValueTree;
    let mut runner = TestRunner::deterministic();
    scenario(spec).new_tree(&mut runner).expect("a scenario").current()
}
