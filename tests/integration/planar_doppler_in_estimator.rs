//! The planar Doppler stage (examples/planar_radar/planar_doppler_stage.rs) inside rio's
//! estimator, on a radar at rest: registered with `RioEstimator::with_stages`, it updates
//! on every scan and reports its rows and figures in the scan's report; it gates a clutter
//! point out and leaves a point without azimuth out with a warning instead of failing the
//! scan; and its model's Jacobians hold on the estimator's own state, where clones and
//! the radar time-offset block sit beside the blocks it reads.

use crate::planar_doppler;
use crate::planar_doppler_stage;

use eskf::{check_jacobians, CheckOptions, Time};
use nalgebra::{UnitQuaternion, Vector3};
use planar_doppler::PlanarDoppler;
use planar_doppler_stage::{PlanarDopplerConfig, PlanarDopplerStage, NAME};
use rio::{EstimatorWarning, RioConfig, RioEstimator, ScanReport};
use sensors::imu::{init_from_state, ImuState, InitSigmas, GRAVITY};
use sensors::{Extrinsics, ImuSample, RadarPoint, RadarScan};

const IMU_RATE_HZ: f64 = 200.0;

/// The paper's mounting: in front of the IMU, pitched 45° down.
fn mounting() -> Extrinsics {
    Extrinsics {
        translation: Vector3::new(0.075, -0.01, -0.04),
        rotation: UnitQuaternion::from_scaled_axis(Vector3::y() * std::f64::consts::FRAC_PI_4),
    }
}

/// The estimator with the planar stage alone, level and at rest at t = 0; the time offset
/// estimated (one more block the model must not depend on), every elevation let through
/// the point filter (so that a point straight above the radar reaches the stage).
fn estimator() -> RioEstimator {
    let mut config = RioConfig::default();
    config.time_offset.estimate = true;
    config.preprocess.max_abs_elevation_deg = 90.0;
    let stage = PlanarDopplerStage::new(PlanarDopplerConfig::from_config(&config, 5f64.to_radians()));
    let init = init_from_state(Time::ZERO, ImuState::default(), &InitSigmas::default());
    let first = ImuSample { t: Time::ZERO, accel: -GRAVITY, gyro: Vector3::zeros() };
    RioEstimator::with_stages(config, &init, first, &mounting(), vec![Box::new(stage)]).unwrap()
}

/// A still scan: eight static points (Doppler 0) across the field of view, then
/// `extra` (clutter, a point without azimuth).
fn scan(t: Time, extra: &[RadarPoint]) -> RadarScan {
    let mut points: Vec<RadarPoint> = (0..8)
        .map(|k| {
            let (azimuth, range) = (-1.0 + 0.28 * k as f64, 1.0 + k as f64);
            RadarPoint {
                position: Vector3::new(azimuth.cos(), azimuth.sin(), 0.0) * range,
                doppler: 0.0,
                intensity: None,
            }
        })
        .collect();
    points.extend_from_slice(extra);
    RadarScan { t, points }
}

/// One second at rest, a scan every 10 IMU samples (20 Hz), each with `extra`.
fn rest(est: &mut RioEstimator, extra: &[RadarPoint]) -> Vec<ScanReport> {
    let mut reports = Vec::new();
    for k in 1..=IMU_RATE_HZ as i64 {
        let t = Time::from_secs_f64(k as f64 / IMU_RATE_HZ);
        if k % 10 == 0 {
            est.push_scan(scan(t, extra));
        }
        reports.extend(est.push_imu(ImuSample { t, accel: -GRAVITY, gyro: Vector3::zeros() }).unwrap());
    }
    reports
}

#[test]
fn the_stage_updates_on_every_scan_and_reports_its_rows() {
    let mut est = estimator();
    assert_eq!(est.scan_stage_names(), vec![NAME]);
    let reports = rest(&mut est, &[]);
    assert_eq!(reports.len(), 20);
    for r in &reports {
        assert_eq!(r.updates(NAME).accepted, 8, "{r:?}");
        assert_eq!(r.updates(NAME).rejected, 0);
        assert_eq!(r.value("planar_doppler_points"), Some(8.0));
        let nis = r.value("planar_doppler_nis").unwrap();
        assert!((0.0..1.0).contains(&nis), "exact Dopplers at the true velocity: NIS {nis}");
        assert!(r.note(NAME).is_none() && r.warnings.is_empty());
    }
    let totals = est.scan_stage::<PlanarDopplerStage>().unwrap().totals();
    assert_eq!((totals.accepted, totals.rejected), (160, 0));
    assert!(est.imu_state().v.norm() < 1e-3, "at rest the velocity stays near zero: {}", est.imu_state().v);
}

#[test]
fn clutter_is_gated_and_a_point_without_azimuth_is_left_out() {
    let mut est = estimator();
    rest(&mut est, &[]);
    let clutter = RadarPoint { position: Vector3::new(3.0, 0.5, 0.0), doppler: 2.0, intensity: None };
    let above = RadarPoint { position: Vector3::new(0.0, 0.0, 2.0), doppler: 0.0, intensity: None };
    for r in rest(&mut est, &[clutter, above]) {
        assert_eq!((r.updates(NAME).accepted, r.updates(NAME).rejected), (8, 1), "{r:?}");
        assert_eq!(r.value("planar_doppler_points"), Some(9.0));
        assert!(
            r.warnings.iter().any(|w| matches!(w, EstimatorWarning::Stage { stage: NAME, message }
                if message.contains("without an azimuth"))),
            "{:?}",
            r.warnings
        );
    }
    assert!(est.imu_state().v.norm() < 1e-3, "the clutter did not move the velocity: {}", est.imu_state().v);
}

#[test]
fn a_scan_without_points_is_a_note() {
    let mut est = estimator();
    est.push_scan(RadarScan { t: Time::from_secs_f64(0.05), points: Vec::new() });
    let reports = est.push_imu(ImuSample { t: Time::from_secs_f64(0.05), accel: -GRAVITY, gyro: Vector3::zeros() });
    let reports = reports.unwrap();
    assert_eq!(reports[0].note(NAME), Some("no point with an azimuth"));
    assert_eq!(reports[0].updates(NAME).accepted, 0);
}

/// The model built as the stage builds it, checked on the estimator's state after a
/// second of scans (seven clones, the time-offset block), moving and turning.
#[test]
fn jacobians_on_the_estimators_own_state() {
    let mut est = estimator();
    rest(&mut est, &[]);
    let blocks = *est.blocks();
    let mut state = est.filter().state().clone();
    state.set(blocks.imu.velocity, Vector3::new(1.2, -0.6, 0.4)).unwrap();
    state.set(blocks.imu.gyro_bias, Vector3::new(0.01, -0.02, 0.005)).unwrap();
    let gyro = Vector3::new(0.3, -0.2, 0.5);
    let points = scan(Time::ZERO, &[]).points;
    let model = PlanarDoppler::new(&blocks, gyro, &points, 0.04, 5f64.to_radians()).unwrap();
    let report = check_jacobians(&model, &state, &CheckOptions::default());
    assert!(report.is_ok(), "{}", report.unwrap_err());
}
