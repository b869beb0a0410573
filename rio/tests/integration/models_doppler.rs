//! The Doppler velocity model (eq. 7): Jacobians over random states, noise-free
//! exactness against an independent kinematic computation, and the sign convention.

use crate::models_support::*;
use eskf::strategies::{vector3, FilterSpec};
use eskf::{check_jacobians, Filter, FilterError, MeasurementModel, So3};
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use proptest::prelude::*;
use rio::models::{Calibration, DopplerVelocity, RadarExtrinsics, MIN_RANGE};
use sensors::imu::ImuBlocks;
use sensors::{Extrinsics, RadarPoint};

fn points(positions: &[Vector3<f64>], dopplers: &[f64]) -> Vec<RadarPoint> {
    positions.iter().zip(dopplers).map(|(p, d)| RadarPoint { position: *p, doppler: *d, intensity: None }).collect()
}

#[test]
fn jacobians_over_random_states() {
    let strategy =
        (scenario(FilterSpec::default()), proptest::collection::vec((radar_point(), -5.0..5.0f64), 1..8), vector3(2.0));
    let worst = check_all(strategy, |(s, pts, gyro)| {
        let (pos, dop): (Vec<_>, Vec<_>) = pts.into_iter().unzip();
        let model = DopplerVelocity::new(&s.imu, s.extrinsics, gyro, &points(&pos, &dop), 0.1).unwrap();
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("doppler: largest Jacobian discrepancy {worst:.2e}");
}

/// The radar's velocity from rigid-body kinematics of the isometries: the radar origin
/// moves at `v_W + ω_W × (R_WI t_IR)` in the world, expressed in `R_WR = R_WI R_IR`.
fn radar_velocity_by_isometries(
    t_wi: &Isometry3<f64>,
    ext: &Extrinsics,
    v_w: &Vector3<f64>,
    omega_i: &Vector3<f64>,
) -> Vector3<f64> {
    let t_wr = t_wi * ext.isometry();
    let lever_w = t_wr.translation.vector - t_wi.translation.vector;
    let omega_w = t_wi.rotation * omega_i;
    t_wr.rotation.inverse() * (v_w + omega_w.cross(&lever_w))
}

#[test]
fn noise_free_doppler_is_exact() {
    let strategy = (scenario(FilterSpec::default()), proptest::collection::vec(vector3(30.0), 1..8), vector3(2.0));
    check_all(strategy, |(s, world_points, omega_true)| {
        let state = s.state();
        let t_wi = Isometry3::from_parts(
            Translation3::from(*state.get(s.imu.position).unwrap()),
            *state.get(s.imu.orientation).unwrap(),
        );
        let ext = s.extrinsics.read(state).unwrap();
        let v_w = *state.get(s.imu.velocity).unwrap();
        let gyro = omega_true + state.get(s.imu.gyro_bias).unwrap();
        let v_r = radar_velocity_by_isometries(&t_wi, &ext, &v_w, &omega_true);
        let t_rw = (t_wi * ext.isometry()).inverse();
        let in_radar: Vec<Vector3<f64>> =
            world_points.iter().map(|w| t_rw * nalgebra::Point3::from(*w)).map(|p| p.coords).collect();
        prop_assume!(in_radar.iter().all(|r| r.norm() > 0.3));
        let dopplers: Vec<f64> = in_radar.iter().map(|r| -r.normalize().dot(&v_r)).collect();
        let model = DopplerVelocity::new(&s.imu, s.extrinsics, gyro, &points(&in_radar, &dopplers), 0.1).unwrap();
        let lin = model.linearize(state).unwrap();
        prop_assert!(lin.residual.amax() < 1e-12 * (1.0 + v_w.norm()), "residual {}", lin.residual);
        Ok(None)
    });
}

/// The sign convention without any velocity formula: the range rate of a static world
/// point, by central differences of its range along the true motion, is the Doppler.
#[test]
fn doppler_is_the_range_rate() {
    let strategy =
        (scenario(FilterSpec { clones: 0..1, landmarks: 0..1, ..FilterSpec::default() }), vector3(10.0), vector3(1.0));
    check_all(strategy, |(s, world_point, omega_true)| {
        let state = s.state();
        let (p, q) = (*state.get(s.imu.position).unwrap(), *state.get(s.imu.orientation).unwrap());
        let v_w = *state.get(s.imu.velocity).unwrap();
        let ext = s.extrinsics.read(state).unwrap().isometry();
        let range_at = |tau: f64| {
            let t_wi = Isometry3::from_parts(
                Translation3::from(p + v_w * tau),
                q * UnitQuaternion::from_scaled_axis(omega_true * tau),
            );
            ((t_wi * ext).inverse() * nalgebra::Point3::from(world_point)).coords.norm()
        };
        let r = ((Isometry3::from_parts(Translation3::from(p), q) * ext).inverse()
            * nalgebra::Point3::from(world_point))
        .coords;
        prop_assume!(r.norm() > 0.5);
        let h = 1e-5;
        let range_rate = (range_at(h) - range_at(-h)) / (2.0 * h);
        let gyro = omega_true + state.get(s.imu.gyro_bias).unwrap();
        let model = DopplerVelocity::new(&s.imu, s.extrinsics, gyro, &points(&[r], &[range_rate]), 0.1).unwrap();
        let residual = model.linearize(state).unwrap().residual[0];
        prop_assert!(residual.abs() < 1e-6 * (1.0 + range_rate.abs()), "range rate {range_rate}, residual {residual}");
        Ok(None)
    });
}

fn level_imu_filter(
    ext: &Extrinsics,
    orientation: So3,
    velocity: Vector3<f64>,
) -> (Filter, ImuBlocks, RadarExtrinsics) {
    let mut f = Filter::new();
    let imu = ImuBlocks {
        position: f.add_block("position", Vector3::zeros(), &[0.1; 3]).unwrap(),
        orientation: f.add_block("orientation", orientation, &[0.01; 3]).unwrap(),
        velocity: f.add_block("velocity", velocity, &[0.5; 3]).unwrap(),
        accel_bias: f.add_block("accel_bias", Vector3::zeros(), &[0.1; 3]).unwrap(),
        gyro_bias: f.add_block("gyro_bias", Vector3::zeros(), &[0.01; 3]).unwrap(),
    };
    let extrinsics = RadarExtrinsics::add_to(&mut f, ext, Calibration::Fixed).unwrap();
    (f, imu, extrinsics)
}

#[test]
fn approaching_a_point_straight_ahead_gives_negative_doppler() {
    // The radar pitched 45° down: tilt the body 45° up so the boresight is level, and
    // fly along it towards a point 5 m straight ahead of the radar.
    let ext = paper_extrinsics();
    let body = UnitQuaternion::from_scaled_axis(Vector3::y() * -std::f64::consts::FRAC_PI_4);
    let boresight_w = body * ext.rotation * Vector3::x();
    assert!((boresight_w - Vector3::x()).norm() < 1e-12);
    let (f, imu, extrinsics) = level_imu_filter(&ext, body, boresight_w * 2.0);
    let ahead = RadarPoint { position: Vector3::new(5.0, 0.0, 0.0), doppler: 0.0, intensity: None };
    let model = DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &[ahead], 0.1).unwrap();
    let predicted = -model.linearize(f.state()).unwrap().residual[0]; // r = 0 − h
    assert!((predicted + 2.0).abs() < 1e-12, "approaching at 2 m/s predicts {predicted}");
    // Flying away: positive.
    let (f, imu, extrinsics) = level_imu_filter(&ext, body, boresight_w * -2.0);
    let model = DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &[ahead], 0.1).unwrap();
    let predicted = -model.linearize(f.state()).unwrap().residual[0];
    assert!((predicted - 2.0).abs() < 1e-12, "receding at 2 m/s predicts {predicted}");
}

#[test]
fn degenerate_points_are_errors_not_nan() {
    let (_, imu, extrinsics) = level_imu_filter(&paper_extrinsics(), So3::identity(), Vector3::x());
    for bad in [Vector3::zeros(), Vector3::new(MIN_RANGE * 0.5, 0.0, 0.0), Vector3::new(f64::NAN, 1.0, 0.0)] {
        let point = RadarPoint { position: bad, doppler: 0.0, intensity: None };
        let err = DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &[point], 0.1).unwrap_err();
        assert!(matches!(err, FilterError::Model { .. }), "{err}");
    }
    let good = RadarPoint { position: Vector3::x(), doppler: f64::INFINITY, intensity: None };
    assert!(DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &[good], 0.1).is_err());
    let good = RadarPoint { position: Vector3::x(), doppler: 0.0, intensity: None };
    assert!(DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &[good], 0.0).is_err());
    assert!(DopplerVelocity::new(&imu, extrinsics, Vector3::new(f64::NAN, 0.0, 0.0), &[good], 0.1).is_err());
}

#[test]
fn an_update_corrects_the_velocity() {
    // Truth: flying at [1, 0.5, 0]; the filter believes [0, 0, 0]. Points all around.
    let ext = paper_extrinsics();
    let truth = Vector3::new(1.0, 0.5, 0.0);
    let (mut f, imu, extrinsics) = level_imu_filter(&ext, So3::identity(), Vector3::zeros());
    let v_r = ext.rotation.inverse() * truth;
    let pts: Vec<RadarPoint> = (0..12)
        .map(|k| {
            let r = spherical(5.0, -1.0 + 0.18 * k as f64, if k % 2 == 0 { 0.4 } else { -0.4 });
            RadarPoint { position: r, doppler: -r.normalize().dot(&v_r), intensity: None }
        })
        .collect();
    let model = DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &pts, 0.01).unwrap();
    let report = f.update(&model).unwrap();
    assert_eq!(report.accepted_groups() + report.rejected_groups(), 12);
    // Per-point gating rejects the first points of a 1 m/s error at σ = 1 cm/s; gate off.
    let (mut f, imu, extrinsics) = level_imu_filter(&ext, So3::identity(), Vector3::zeros());
    let model = DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &pts, 0.01).unwrap();
    f.update_with(&model, eskf::Gating::Off).unwrap();
    let v = f.state().get(imu.velocity).unwrap();
    assert!((v - truth).norm() < 0.02, "velocity after one update {v}");
}

/// With `point_noise` set, each row's variance is σ² plus the direction error projected
/// on the radar velocity, `g Σ_r gᵀ` with `g = ∂h/∂r` (checked by central differences).
#[test]
fn direction_noise_enters_the_row_variance() {
    use rio::models::{PointNoise, SphericalSigmas};
    let ext = paper_extrinsics();
    let v_w = Vector3::new(0.8, -0.3, 0.2);
    let (f, imu, extrinsics) = level_imu_filter(&ext, So3::identity(), v_w);
    let position = Vector3::new(4.0, 1.0, -0.5);
    let noise = PointNoise::Spherical(SphericalSigmas { range: 0.04, azimuth: 0.026, elevation: 0.052 });
    let mut model =
        DopplerVelocity::new(&imu, extrinsics, Vector3::zeros(), &points(&[position], &[0.0]), 0.05).unwrap();
    let plain = model.linearize(f.state()).unwrap().noise.to_matrix()[(0, 0)];
    model.point_noise = Some(noise);
    let with = model.linearize(f.state()).unwrap().noise.to_matrix()[(0, 0)];
    // h(r) = −(r/|r|)ᵀ v_R, differentiated numerically.
    let v_r = model.radar_velocity(f.state()).unwrap();
    let h = |r: Vector3<f64>| -(r / r.norm()).dot(&v_r);
    let mut g = nalgebra::Matrix1x3::zeros();
    for k in 0..3 {
        let mut e = Vector3::zeros();
        e[k] = 1e-6;
        g[k] = (h(position + e) - h(position - e)) / 2e-6;
    }
    let expected = 0.05f64.powi(2) + (g * noise.covariance(&position).unwrap() * g.transpose())[(0, 0)];
    assert!((plain - 0.0025).abs() < 1e-15);
    assert!((with - expected).abs() < 1e-7 * expected, "{with} vs {expected}");
    assert!(with > plain);
}
