//! The planar radar's Doppler model (examples/planar_radar) against the framework's
//! Jacobian checker over random states, extrinsics and points, calibration estimated
//! and fixed; its prediction against an independent rigid-body computation for points
//! at zero elevation; and its elevation noise against a numerical integral.

use crate::planar_doppler;

use eskf::strategies::{unit_quaternion, vector3};
use eskf::{check_jacobians, CheckOptions, Filter, MeasurementModel, Noise};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use planar_doppler::{elevation_moments, PlanarDoppler};
use proptest::prelude::*;
use rio::estimator::EstimatorBlocks;
use rio::models::{Calibration, RadarExtrinsics};
use sensors::imu::{init_from_state, ImuBlocks, ImuState, InitSigmas};
use sensors::{Extrinsics, RadarPoint, Time};

/// Points in a planar radar's field of view: 0.3–10 m, ±60° azimuth, z = 0.
fn planar_points() -> impl Strategy<Value = Vec<RadarPoint>> {
    prop::collection::vec((0.3..10.0f64, -1.05..1.05f64, -3.0..3.0f64), 1..8).prop_map(|v| {
        v.into_iter()
            .map(|(range, a, doppler)| RadarPoint {
                position: Vector3::new(a.cos(), a.sin(), 0.0) * range,
                doppler,
                intensity: None,
            })
            .collect()
    })
}

/// Extrinsics: the paper's mounting, or any rotation up to 2 m away.
fn extrinsics() -> impl Strategy<Value = Extrinsics> {
    let paper = Extrinsics {
        translation: Vector3::new(0.075, -0.01, -0.04),
        rotation: UnitQuaternion::from_scaled_axis(Vector3::y() * std::f64::consts::FRAC_PI_4),
    };
    prop_oneof![
        Just(paper),
        (vector3(2.0), unit_quaternion()).prop_map(|(translation, rotation)| Extrinsics { translation, rotation })
    ]
}

/// A filter with the blocks rio's estimator gives its stages: the IMU's and the extrinsics.
struct Setup {
    filter: Filter,
    blocks: EstimatorBlocks,
}

fn setup(state: ImuState, ext: &Extrinsics, estimated: bool) -> Setup {
    let mut filter = Filter::new();
    let imu = ImuBlocks::add_to(&mut filter, &init_from_state(Time::ZERO, state, &InitSigmas::default())).unwrap();
    let calibration = if estimated {
        Calibration::Estimated { translation_sigma: 0.05, rotation_sigma: 0.05 }
    } else {
        Calibration::Fixed
    };
    let extrinsics = RadarExtrinsics::add_to(&mut filter, ext, calibration).unwrap();
    Setup { filter, blocks: EstimatorBlocks { imu, extrinsics, time_offset: None } }
}

fn imu_state() -> impl Strategy<Value = ImuState> {
    (vector3(10.0), unit_quaternion(), vector3(3.0), vector3(0.2), vector3(0.05))
        .prop_map(|(p, q, v, b_a, b_g)| ImuState { p, q, v, b_a, b_g })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 64 } else { 512 }))]

    #[test]
    fn planar_doppler_jacobians(
        state in imu_state(),
        ext in extrinsics(),
        estimated in any::<bool>(),
        gyro in vector3(2.0),
        points in planar_points(),
        beam_deg in 0.0..15.0f64,
    ) {
        let s = setup(state, &ext, estimated);
        let model = PlanarDoppler::new(&s.blocks, gyro, &points, 0.04, beam_deg.to_radians()).unwrap();
        // check_undeclared: position and accel bias are not read, and the residual must not move with them.
        let report = check_jacobians(&model, s.filter.state(), &CheckOptions::default());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
    }

    /// Noise-free: a point at zero elevation, its Doppler from the rigid-body velocity of
    /// the radar origin (isometries, no Doppler formula of the model), has residual 0.
    #[test]
    fn prediction_is_exact_at_zero_elevation(
        state in imu_state(),
        ext in extrinsics(),
        gyro in vector3(2.0),
        points in planar_points(),
    ) {
        let s = setup(state, &ext, true);
        let world_from_imu = Isometry3::from_parts(Translation3::from(state.p), state.q);
        let world_from_radar = world_from_imu * ext.isometry();
        let omega_w = state.q * (gyro - state.b_g); // true rate, world frame
        let radar_origin_velocity = state.v + omega_w.cross(&(world_from_radar.translation.vector - state.p));
        let exact: Vec<RadarPoint> = points
            .iter()
            .map(|p| {
                // The range rate of a static world point: −(unit line of sight) · (radar velocity), world frame.
                let line_of_sight = world_from_radar.rotation * p.position.normalize();
                RadarPoint { doppler: -line_of_sight.dot(&radar_origin_velocity), ..*p }
            })
            .collect();
        let model = PlanarDoppler::new(&s.blocks, gyro, &exact, 0.04, 0.1).unwrap();
        let lin = model.linearize(s.filter.state()).unwrap();
        let scale = 1.0 + radar_origin_velocity.norm();
        prop_assert!(lin.residual.amax() < 1e-12 * scale, "residuals {}", lin.residual);
    }
}

/// The noise is the mean square of the elevation error over a uniform beam, by quadrature.
#[test]
fn elevation_noise_is_the_mean_square_over_the_beam() {
    let s = setup(
        ImuState { v: Vector3::new(1.2, -0.4, 0.7), ..ImuState::default() },
        &Extrinsics { translation: Vector3::zeros(), rotation: UnitQuaternion::identity() },
        false,
    );
    let (beam, sigma) = (10f64.to_radians(), 0.04);
    let point = RadarPoint { position: Vector3::new(2.0, 1.0, 0.0), doppler: 0.0, intensity: None };
    let model = PlanarDoppler::new(&s.blocks, Vector3::zeros(), [&point], sigma, beam).unwrap();
    let Noise::Diagonal(variance) = model.linearize(s.filter.state()).unwrap().noise else { panic!("diagonal noise") };
    // Identity pose and extrinsics: v_R = v_W.
    let (v, u) = (Vector3::new(1.2, -0.4, 0.7), point.position.normalize());
    let steps = 20_000;
    let mean_square = (0..steps)
        .map(|k| {
            let e = -beam + 2.0 * beam * (k as f64 + 0.5) / steps as f64;
            let n = u * e.cos() + Vector3::z() * e.sin();
            (-n.dot(&v) + u.dot(&v)).powi(2) // d − h
        })
        .sum::<f64>()
        / steps as f64;
    assert!(
        (variance[0] - sigma * sigma - mean_square).abs() < 1e-7 * mean_square,
        "{} vs {}",
        variance[0],
        mean_square
    );
    // The series and the closed form meet at the switch-over.
    let (below, above) = (elevation_moments(0.05 - 1e-12), elevation_moments(0.05 + 1e-12));
    assert!((below.0 / above.0 - 1.0).abs() < 1e-6 && (below.1 / above.1 - 1.0).abs() < 1e-6);
}

#[test]
fn points_without_azimuth_are_errors() {
    let s = setup(ImuState::default(), &Extrinsics::identity(), false);
    let above = RadarPoint { position: Vector3::new(0.0, 0.0, 2.0), doppler: 0.1, intensity: None };
    assert!(PlanarDoppler::new(&s.blocks, Vector3::zeros(), [&above], 0.04, 0.1).is_err());
}
