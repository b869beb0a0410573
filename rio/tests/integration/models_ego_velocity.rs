//! The bias-compensated ego-velocity model: Jacobians over random states, noise-free
//! exactness, and, over many simulated AWR1843-like scans with noisy directions, that it
//! removes the errors-in-variables attenuation the plain least squares has and that its
//! covariance matches the scatter of its estimates.

use crate::models_support::*;
use eskf::strategies::{vector3, FilterSpec};
use eskf::{check_jacobians, Filter, FilterError, MeasurementModel};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use rio::doppler::noise_level::{DopplerNoiseLevel, ScanResiduals};
use rio::models::{Calibration, EgoVelocity, PointNoise, RadarExtrinsics, SphericalSigmas};
use sensors::imu::ImuBlocks;
use sensors::trajectory::GaussianRng;
use sensors::RadarPoint;

fn points(positions: &[Vector3<f64>], dopplers: &[f64]) -> Vec<RadarPoint> {
    positions.iter().zip(dopplers).map(|(p, d)| RadarPoint { position: *p, doppler: *d, intensity: None }).collect()
}

/// The AWR1843 defaults of the simulator and the estimator: 4 cm, 1.5°, 3°.
fn awr_noise() -> PointNoise {
    PointNoise::Spherical(SphericalSigmas { range: 0.04, azimuth: 1.5f64.to_radians(), elevation: 3.0f64.to_radians() })
}

#[test]
fn jacobians_over_random_states() {
    // Dopplers of a random radar velocity with 0.1 m/s noise. A few random points can be
    // nearly coplanar: then z is far off along the weak direction (its covariance says so),
    // |r| reaches 1e4 m/s and a central difference's rounding (eps |r| / step) exceeds the
    // checker's tolerance although the Jacobian is exact; such cases are skipped.
    let strategy = (
        scenario(FilterSpec::default()),
        proptest::collection::vec((radar_point(), -1.0..1.0f64), 3..10),
        vector3(5.0),
        vector3(2.0),
    );
    let worst = check_all(strategy, |(s, pts, v_r, gyro)| {
        let (pos, dop): (Vec<_>, Vec<_>) =
            pts.into_iter().map(|(p, n)| (p, -p.normalize().dot(&v_r) + 0.1 * n)).unzip();
        let built =
            EgoVelocity::from_points(s.state(), &s.imu, s.extrinsics, gyro, &points(&pos, &dop), 0.1, &awr_noise());
        // Random points may not span three directions: that is an error, not a NaN.
        let Ok(model) = built else { return Ok(None) };
        prop_assert!(model.covariance.iter().all(|c| c.is_finite()));
        if model.measured.norm() > 100.0 {
            return Ok(None);
        }
        let report = check_jacobians(&model, s.state(), &options());
        prop_assert!(report.is_ok(), "{}", report.unwrap_err());
        Ok(Some(report.unwrap()))
    });
    eprintln!("ego-velocity: largest Jacobian discrepancy {worst:.2e}");
}

/// A level IMU with the paper's radar mounting, moving at `velocity` (world frame).
fn level_filter(velocity: Vector3<f64>) -> (Filter, ImuBlocks, RadarExtrinsics) {
    let mut f = Filter::new();
    let imu = ImuBlocks {
        position: f.add_block("position", Vector3::zeros(), &[0.1; 3]).unwrap(),
        orientation: f.add_block("orientation", eskf::So3::identity(), &[0.01; 3]).unwrap(),
        velocity: f.add_block("velocity", velocity, &[0.5; 3]).unwrap(),
        accel_bias: f.add_block("accel_bias", Vector3::zeros(), &[0.1; 3]).unwrap(),
        gyro_bias: f.add_block("gyro_bias", Vector3::zeros(), &[0.01; 3]).unwrap(),
    };
    let extrinsics = RadarExtrinsics::add_to(&mut f, &paper_extrinsics(), Calibration::Fixed).unwrap();
    (f, imu, extrinsics)
}

/// [`level_filter`] with only the velocity estimated (the rest exact parameters), so that
/// the truth is a draw from the filter's prior.
fn velocity_only_filter(velocity: Vector3<f64>) -> (Filter, ImuBlocks, RadarExtrinsics) {
    let mut f = Filter::new();
    let imu = ImuBlocks {
        position: f.add_parameter("position", Vector3::zeros()).unwrap(),
        orientation: f.add_parameter("orientation", eskf::So3::identity()).unwrap(),
        velocity: f.add_block("velocity", velocity, &[0.5; 3]).unwrap(),
        accel_bias: f.add_parameter("accel_bias", Vector3::zeros()).unwrap(),
        gyro_bias: f.add_parameter("gyro_bias", Vector3::zeros()).unwrap(),
    };
    let extrinsics = RadarExtrinsics::add_to(&mut f, &paper_extrinsics(), Calibration::Fixed).unwrap();
    (f, imu, extrinsics)
}

/// The radar velocity (radar frame) of the level IMU moving at `v_w` without rotation.
fn radar_velocity_of(v_w: &Vector3<f64>) -> Vector3<f64> {
    paper_extrinsics().rotation.inverse() * v_w
}

#[test]
fn noise_free_points_measure_the_radar_velocity_exactly() {
    let v_w = Vector3::new(0.8, -0.3, 0.2);
    let (f, imu, ext) = level_filter(v_w);
    let v_r = radar_velocity_of(&v_w);
    let mut rng = GaussianRng::new(7);
    let positions: Vec<Vector3<f64>> = (0..40)
        .map(|_| spherical(0.5 + 9.0 * rng.uniform(), (rng.uniform() - 0.5) * 2.0, (rng.uniform() - 0.5) * 0.5))
        .collect();
    let dopplers: Vec<f64> = positions.iter().map(|p| -p.normalize().dot(&v_r)).collect();
    // Without direction noise there is nothing to compensate: z is the exact v_R.
    let exact = PointNoise::Isotropic { sigma: 0.0 };
    let model =
        EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &points(&positions, &dopplers), 0.04, &exact)
            .unwrap();
    assert!((model.measured - v_r).norm() < 1e-12, "{} vs {v_r}", model.measured);
    assert_eq!(model.attenuation, Matrix3::zeros());
    let lin = model.linearize(f.state()).unwrap();
    assert!(lin.residual.amax() < 1e-12, "residual {}", lin.residual);
}

/// One simulated scan: `n` static points spread over the AWR1843 field of view (±60°
/// azimuth, ±15° elevation, 0.5–8 m), their measured directions corrupted in azimuth and
/// elevation and their Dopplers by 0.04 m/s.
fn noisy_scan(rng: &mut GaussianRng, v_r: &Vector3<f64>, n: usize) -> Vec<RadarPoint> {
    (0..n)
        .map(|_| {
            let (range, az, el) = (
                0.5 + 7.5 * rng.uniform(),
                (rng.uniform() - 0.5) * 120f64.to_radians(),
                (rng.uniform() - 0.5) * 30f64.to_radians(),
            );
            let doppler = -spherical(1.0, az, el).dot(v_r) + 0.04 * rng.normal();
            let measured = spherical(
                range + 0.04 * rng.normal(),
                az + 1.5f64.to_radians() * rng.normal(),
                el + 3.0f64.to_radians() * rng.normal(),
            );
            RadarPoint { position: measured, doppler, intensity: None }
        })
        .collect()
}

#[test]
fn the_attenuated_prediction_matches_the_scans_and_their_scatter() {
    // Flying forward and down: the radar (pitched 45° down) sees this velocity partly
    // across its narrow elevation span, where noisy directions attenuate the estimate.
    let v_w = Vector3::new(1.0, 0.2, -0.5);
    let (f, imu, ext) = level_filter(v_w);
    let v_r = radar_velocity_of(&v_w);
    let mut rng = GaussianRng::new(11);
    let trials = 2000;
    let (mut mean_plain, mut mean_compensated) = (Vector3::zeros(), Vector3::zeros());
    let (mut mean_residual, mut nees) = (Vector3::zeros(), 0.0);
    for _ in 0..trials {
        let scan = noisy_scan(&mut rng, &v_r, 40);
        let model =
            EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &scan, 0.04, &awr_noise()).unwrap();
        // The filter's residual at the true state: z − (I − A) v_R.
        let residual = model.linearize(f.state()).unwrap().residual;
        let e = Vector3::new(residual[0], residual[1], residual[2]);
        mean_plain += model.measured / trials as f64;
        mean_compensated += model.compensated().unwrap() / trials as f64;
        mean_residual += e / trials as f64;
        nees += (e.transpose() * model.covariance.try_inverse().unwrap() * e)[(0, 0)] / trials as f64;
    }
    let plain_bias = mean_plain - v_r;
    let compensated_bias = mean_compensated - v_r;
    eprintln!("v_R {v_r:?}\nplain bias {plain_bias:?}\ncompensated bias {compensated_bias:?}\nmean residual {mean_residual:?}\nNEES {nees:.3}");
    // The plain least squares is attenuated (mostly along radar z, the elevation axis) ...
    assert!(plain_bias.norm() > 0.02, "the plain least squares is biased: {plain_bias:?}");
    // ... by what A predicts: the residual about the attenuated prediction has no bias
    // beyond its standard error (about 0.06 / sqrt(2000) = 0.0013 m/s along z), ...
    assert!(mean_residual.norm() < 0.3 * plain_bias.norm(), "residual {mean_residual:?} vs plain {plain_bias:?}");
    assert!(compensated_bias.norm() < 0.3 * plain_bias.norm(), "{compensated_bias:?} vs plain {plain_bias:?}");
    // ... and the stated covariance matches its scatter: the average NEES of a 3-vector is 3
    // (2000 trials: its standard error is about 0.055).
    assert!((2.7..3.4).contains(&nees), "average NEES {nees}");
}

/// Fusing many scans in a row keeps the filter honest: the posterior velocity error
/// matches the posterior covariance. This is what the attenuated prediction is for: a
/// measurement corrected by `A v̂_R` at the prior would feed part of the prior's error back
/// as news, and after a few scans claim more certainty along radar z than it has.
#[test]
fn sequential_updates_stay_consistent() {
    let v_w = Vector3::new(1.0, 0.2, -0.5);
    let v_r = radar_velocity_of(&v_w);
    let mut rng = GaussianRng::new(5);
    let (trials, scans) = (300, 30);
    let mut nees = 0.0;
    for _ in 0..trials {
        // A prior drawn from its own covariance (0.5 m/s per axis).
        let start = v_w + Vector3::new(rng.normal(), rng.normal(), rng.normal()) * 0.5;
        let (mut f, imu, ext) = velocity_only_filter(start);
        for _ in 0..scans {
            let scan = noisy_scan(&mut rng, &v_r, 40);
            let model =
                EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &scan, 0.04, &awr_noise()).unwrap();
            f.update_with(&model, eskf::Gating::Off).unwrap();
        }
        let e = f.state().get(imu.velocity).unwrap() - v_w;
        let p = f.covariance_of(&[imu.velocity.into()]).unwrap();
        let p = Matrix3::from_iterator(p.iter().copied());
        nees += (e.transpose() * p.try_inverse().unwrap() * e)[(0, 0)] / trials as f64;
    }
    // 300 trials: the standard error of the average NEES is about 0.14.
    eprintln!("average NEES after {scans} scans: {nees:.3}");
    assert!((2.5..3.5).contains(&nees), "average NEES {nees}");
}

#[test]
fn too_few_or_degenerate_points_are_errors() {
    let (f, imu, ext) = level_filter(Vector3::x());
    // Three points fix a velocity but leave no residual to measure the scan's scatter by.
    let three = [Vector3::new(2.0, 0.0, 0.0), Vector3::new(2.0, 1.0, 0.0), Vector3::new(2.0, 0.0, 1.0)];
    let two = points(&three, &[0.1, 0.2, 0.0]);
    let e = EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &two, 0.04, &awr_noise()).unwrap_err();
    assert!(matches!(e, FilterError::Model { .. }) && e.to_string().contains("at least 4"), "{e}");
    // Four points in one direction span one dimension only.
    let line: Vec<Vector3<f64>> = (1..=4).map(|k| Vector3::new(k as f64, 0.0, 0.0)).collect();
    let same = points(&line, &[0.1; 4]);
    let e = EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &same, 0.04, &awr_noise()).unwrap_err();
    assert!(e.to_string().contains("span"), "{e}");
    let nan = points(
        &[Vector3::new(2.0, 0.0, 0.0), Vector3::new(2.0, 1.0, 0.0), Vector3::new(f64::NAN, 0.0, 1.0)],
        &[0.0; 3],
    );
    assert!(EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &nan, 0.04, &awr_noise()).is_err());
    let fine =
        points(&[Vector3::new(2.0, 0.0, 0.0), Vector3::new(2.0, 1.0, 0.0), Vector3::new(2.0, 0.0, 1.0)], &[0.0; 3]);
    assert!(EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &fine, 0.0, &awr_noise()).is_err());
}

/// A scan as [`noisy_scan`] with every noise `scale` times the AWR1843 defaults and
/// `ghosts` clutter points (Dopplers uniform in ±2 m/s).
fn scaled_scan(rng: &mut GaussianRng, v_r: &Vector3<f64>, n: usize, ghosts: usize, scale: f64) -> Vec<RadarPoint> {
    (0..n + ghosts)
        .map(|k| {
            let (range, az, el) = (
                0.5 + 7.5 * rng.uniform(),
                (rng.uniform() - 0.5) * 120f64.to_radians(),
                (rng.uniform() - 0.5) * 30f64.to_radians(),
            );
            let static_doppler = -spherical(1.0, az, el).dot(v_r) + scale * 0.04 * rng.normal();
            let doppler = if k < n { static_doppler } else { 4.0 * rng.uniform() - 2.0 };
            let measured = spherical(
                range + scale * 0.04 * rng.normal(),
                az + scale * 1.5f64.to_radians() * rng.normal(),
                el + scale * 3.0f64.to_radians() * rng.normal(),
            );
            RadarPoint { position: measured, doppler, intensity: None }
        })
        .collect()
}

/// σ of the filter's predicted velocity in [`learnt_noise`], m/s per axis.
const PRIOR_SIGMA: f64 = 0.01;

/// A filter whose velocity is the truth `velocity` plus a draw from its own covariance,
/// `PRIOR_SIGMA²` per axis (the rest exact parameters): a consistent prediction.
fn predicting_filter(rng: &mut GaussianRng, velocity: Vector3<f64>) -> (Filter, ImuBlocks, RadarExtrinsics) {
    let mut f = Filter::new();
    let error = Vector3::new(rng.normal(), rng.normal(), rng.normal()) * PRIOR_SIGMA;
    let imu = ImuBlocks {
        position: f.add_parameter("position", Vector3::zeros()).unwrap(),
        orientation: f.add_parameter("orientation", eskf::So3::identity()).unwrap(),
        velocity: f.add_block("velocity", velocity + error, &[PRIOR_SIGMA; 3]).unwrap(),
        accel_bias: f.add_parameter("accel_bias", Vector3::zeros()).unwrap(),
        gyro_bias: f.add_parameter("gyro_bias", Vector3::zeros()).unwrap(),
    };
    let extrinsics = RadarExtrinsics::add_to(&mut f, &paper_extrinsics(), Calibration::Fixed).unwrap();
    (f, imu, extrinsics)
}

/// The Doppler stage's noise learning over simulated scans (RANSAC, the static points at
/// the scan's noise level, the residuals about the filter's prediction, the learnt level),
/// for a radar `scale` times as noisy as configured: the learnt level.
fn learnt_noise(scale: f64, seed: u64) -> DopplerNoiseLevel {
    use rio::doppler::ransac::{estimate_ego_velocity, RansacConfig};
    use rio::doppler::static_points::{clipped_variance, select_static};
    use rio::models::{direction_covariance, EgoVelocityNoise};
    let configured = awr_noise();
    let mut level = DopplerNoiseLevel::new(0.04, 1.5f64.to_radians() * 3.0f64.to_radians());
    let mut rng = GaussianRng::new(seed);
    let band = eskf::chi2::quantile(0.99, 1).sqrt();
    for k in 0..445u64 {
        // 3 s at rest first, as every start has: the rest fixes the Doppler noise alone.
        let speed = if k < 45 { 0.0 } else { 0.3 + 1.2 * rng.uniform() };
        let v_w = Vector3::new(rng.normal(), rng.normal(), 0.5 * rng.normal()).normalize() * speed;
        let (mut f, imu, ext) = predicting_filter(&mut rng, v_w);
        let v_r = radar_velocity_of(&v_w);
        let scan = scaled_scan(&mut rng, &v_r, 40, 6, scale);
        let Ok(seed) = estimate_ego_velocity(&scan, &RansacConfig::default(), k) else { continue };
        let kappa = level.direction_scale().max(1.0);
        let working = configured.with_angles_scaled(kappa.sqrt());
        let sigma_d = level.doppler_variance().sqrt().max(0.04);
        let spread = |p: &RadarPoint, v: &Vector3<f64>| {
            let c =
                direction_covariance(&p.position, &configured).map_or(f64::NAN, |s| (v.transpose() * s * v)[(0, 0)]);
            (sigma_d * sigma_d + c).sqrt()
        };
        let Some(sel) = select_static(&scan, &seed.inliers, &spread, band, 6) else { continue };
        let statics: Vec<RadarPoint> = sel.indices.iter().map(|&i| scan[i]).collect();
        let noise = EgoVelocityNoise {
            doppler_sigma: sigma_d,
            point_noise: working,
            direction_scale: level.direction_scale() / kappa,
            unmodelled_attenuation: 0.0,
            kept_variance: clipped_variance(band),
        };
        let Ok(model) = EgoVelocity::from_points_with(f.state(), &imu, ext, Vector3::zeros(), &statics, &noise) else {
            continue;
        };
        let (v, covariance) = model.predicted(&mut f).unwrap();
        if let Some(r) = ScanResiduals::about_prediction(&statics, &v, &covariance, &configured, clipped_variance(band))
        {
            level.observe(&r);
        }
    }
    level
}

#[test]
fn the_learnt_noise_level_follows_the_radar() {
    // 45 scans at rest, then 400 at 0.3-1.5 m/s, of 40 static points and 6 clutter points,
    // about predictions 1 cm/s off per axis. Measured: Doppler σ within 6 % and the angular
    // ratio within 2 % of the truth at every scale.
    for scale in [0.5, 1.0, 2.0] {
        let level = learnt_noise(scale, 9);
        let (sigma, ratio) = (level.doppler_variance().sqrt(), level.direction_scale().sqrt());
        eprintln!(
            "radar noise x{scale}: learnt Doppler sigma {sigma:.4} m/s (truth {:.3}), angles x{ratio:.3}",
            0.04 * scale
        );
        assert!((sigma / (0.04 * scale) - 1.0).abs() < 0.1, "x{scale}: Doppler sigma {sigma}");
        assert!((ratio / scale - 1.0).abs() < 0.1, "x{scale}: angular ratio {ratio}");
    }
}

#[test]
fn the_prediction_and_its_covariance_are_the_filters() {
    // Only the velocity estimated, σ 0.5 m/s per axis: the radar velocity's covariance is
    // R_IRᵀ (0.25 I) R_IR = 0.25 I, whatever the mounting.
    let v_w = Vector3::new(0.8, -0.3, 0.2);
    let (mut f, imu, ext) = velocity_only_filter(v_w);
    let mut rng = GaussianRng::new(2);
    let scan = scaled_scan(&mut rng, &radar_velocity_of(&v_w), 30, 0, 1.0);
    let model = EgoVelocity::from_points(f.state(), &imu, ext, Vector3::zeros(), &scan, 0.04, &awr_noise()).unwrap();
    let (v, covariance) = model.predicted(&mut f).unwrap();
    assert!((v - radar_velocity_of(&v_w)).norm() < 1e-12);
    assert!((covariance - Matrix3::identity() * 0.25).norm() < 1e-12, "{covariance}");
}

#[test]
fn attenuation_beyond_the_model_is_carried_as_noise() {
    use rio::models::EgoVelocityNoise;
    let v_w = Vector3::new(1.2, 0.0, 0.4);
    let (f, imu, ext) = level_filter(v_w);
    let mut rng = GaussianRng::new(4);
    let scan = scaled_scan(&mut rng, &radar_velocity_of(&v_w), 30, 0, 1.0);
    let noise = EgoVelocityNoise::configured(0.04, awr_noise());
    let modelled = EgoVelocity::from_points_with(f.state(), &imu, ext, Vector3::zeros(), &scan, &noise).unwrap();
    let beyond = EgoVelocityNoise { unmodelled_attenuation: 1.5, ..noise };
    let model = EgoVelocity::from_points_with(f.state(), &imu, ext, Vector3::zeros(), &scan, &beyond).unwrap();
    let missed = modelled.attenuation * radar_velocity_of(&v_w) * 1.5;
    assert_eq!(model.measured, modelled.measured);
    assert!((model.covariance - modelled.covariance - missed * missed.transpose()).norm() < 1e-15);
}
