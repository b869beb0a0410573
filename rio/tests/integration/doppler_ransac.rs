//! RANSAC ego-velocity on synthetic scans with the AWR1843's field of view.

use nalgebra::Vector3;
use proptest::prelude::*;
use rio::doppler::ransac::{estimate_ego_velocity, RansacConfig, RansacError};
use sensors::data::RadarPoint;
use sensors::trajectory::GaussianRng;

fn uniform(rng: &mut GaussianRng, low: f64, high: f64) -> f64 {
    low + (high - low) * rng.uniform()
}

/// A scan of `n` static points seen from a radar moving at `velocity`; the first
/// `outliers` get a Doppler offset of 0.5–3 m/s (a moving target), so that they are
/// outliers of the true model whatever the threshold below 0.5.
fn synthetic_scan(
    rng: &mut GaussianRng,
    velocity: &Vector3<f64>,
    n: usize,
    outliers: usize,
    noise: f64,
) -> Vec<RadarPoint> {
    (0..n)
        .map(|i| {
            let azimuth = uniform(rng, -60.0, 60.0).to_radians();
            let elevation = uniform(rng, -15.0, 15.0).to_radians();
            let range = uniform(rng, 0.5, 10.0);
            let u = Vector3::new(elevation.cos() * azimuth.cos(), elevation.cos() * azimuth.sin(), elevation.sin());
            let mut doppler = -u.dot(velocity) + noise * rng.normal();
            if i < outliers {
                let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                doppler += sign * uniform(rng, 0.5, 3.0);
            }
            RadarPoint { position: u * range, doppler, intensity: None }
        })
        .collect()
}

#[test]
fn noise_free_with_15_percent_outliers_is_exact() {
    let mut rng = GaussianRng::new(11);
    let velocity = Vector3::new(1.2, -0.4, 0.3);
    let points = synthetic_scan(&mut rng, &velocity, 100, 15, 0.0);
    let estimate = estimate_ego_velocity(&points, &RansacConfig::default(), 1).unwrap();
    assert_eq!(estimate.inliers, (15..100).collect::<Vec<_>>());
    assert!((estimate.velocity - velocity).norm() < 1e-12, "{}", estimate.velocity);
    assert!(estimate.covariance.norm() < 1e-20, "noise-free residuals give zero spread");
    assert!(estimate.hypotheses >= 1 && estimate.condition_number < 20.0);
}

#[test]
fn noisy_scan_is_recovered_within_its_covariance() {
    let velocity = Vector3::new(-0.8, 0.6, -0.2);
    let sigma = 0.03;
    let config = RansacConfig { doppler_sigma_m_s: Some(sigma), ..Default::default() };
    let mut worst_mahalanobis: f64 = 0.0;
    for seed in 0..20 {
        let mut rng = GaussianRng::new(100 + seed);
        let points = synthetic_scan(&mut rng, &velocity, 80, 24, sigma);
        let estimate = estimate_ego_velocity(&points, &config, seed).unwrap();
        let error = estimate.velocity - velocity;
        assert!(error.norm() < 0.1, "seed {seed}: error {error}");
        let outliers_kept = estimate.inliers.iter().filter(|&&i| i < 24).count();
        assert_eq!(outliers_kept, 0, "seed {seed}");
        assert!(estimate.inliers.len() >= 50, "seed {seed}: {} inliers", estimate.inliers.len());
        let m = error.dot(&(estimate.covariance.try_inverse().unwrap() * error));
        worst_mahalanobis = worst_mahalanobis.max(m);
    }
    // chi-squared with 3 dof: P(> 16.3) = 1e-3 per scan.
    assert!(worst_mahalanobis < 16.3, "{worst_mahalanobis}");
}

#[test]
fn estimated_sigma_matches_the_noise() {
    let mut rng = GaussianRng::new(5);
    let velocity = Vector3::new(0.5, 0.0, 0.1);
    let points = synthetic_scan(&mut rng, &velocity, 150, 20, 0.03);
    let estimate = estimate_ego_velocity(&points, &RansacConfig::default(), 9).unwrap();
    assert!((estimate.doppler_sigma - 0.03).abs() < 0.008, "{}", estimate.doppler_sigma);
}

#[test]
fn same_seed_same_result() {
    let mut rng = GaussianRng::new(8);
    let points = synthetic_scan(&mut rng, &Vector3::new(0.3, 0.3, 0.0), 60, 20, 0.02);
    let config = RansacConfig::default();
    let a = estimate_ego_velocity(&points, &config, 77).unwrap();
    let b = estimate_ego_velocity(&points, &config, 77).unwrap();
    assert_eq!(a, b);
}

#[test]
fn too_few_points_is_an_error() {
    let config = RansacConfig::default();
    assert_eq!(estimate_ego_velocity(&[], &config, 0), Err(RansacError::TooFewPoints { usable: 0, required: 6 }));
    let mut rng = GaussianRng::new(1);
    let two = synthetic_scan(&mut rng, &Vector3::x(), 2, 0, 0.0);
    let three_point_config = RansacConfig { min_inliers: 3, ..Default::default() };
    assert_eq!(
        estimate_ego_velocity(&two, &three_point_config, 0),
        Err(RansacError::TooFewPoints { usable: 2, required: 3 })
    );
    // Non-finite and origin points do not count.
    let mut bad = synthetic_scan(&mut rng, &Vector3::x(), 6, 0, 0.0);
    bad[0].doppler = f64::NAN;
    bad[1].position = Vector3::zeros();
    bad[2].position.x = f64::INFINITY;
    assert_eq!(estimate_ego_velocity(&bad, &config, 0), Err(RansacError::TooFewPoints { usable: 3, required: 6 }));
}

#[test]
fn exactly_three_points_fit_exactly() {
    let config = RansacConfig { min_inliers: 3, ..Default::default() };
    let velocity = Vector3::new(1.0, 2.0, -0.5);
    let points: Vec<_> = [Vector3::x(), Vector3::y(), Vector3::z()]
        .iter()
        .map(|u| RadarPoint { position: u * 2.0, doppler: -u.dot(&velocity), intensity: None })
        .collect();
    let estimate = estimate_ego_velocity(&points, &config, 0).unwrap();
    assert!((estimate.velocity - velocity).norm() < 1e-12);
    assert!(estimate.covariance.iter().all(|x| x.is_finite()) && estimate.covariance[(0, 0)] > 0.0);
}

#[test]
fn collinear_and_coplanar_points_are_degenerate() {
    let config = RansacConfig::default();
    let velocity = Vector3::new(1.0, 0.5, 0.0);
    let along_one_ray: Vec<_> = (1..30)
        .map(|i| {
            let position = Vector3::new(1.0, 0.2, 0.1) * (i as f64 * 0.3);
            RadarPoint { position, doppler: -position.normalize().dot(&velocity), intensity: None }
        })
        .collect();
    assert_eq!(estimate_ego_velocity(&along_one_ray, &config, 0), Err(RansacError::DegenerateGeometry));

    // All points at zero elevation: v_z is unobservable.
    let mut rng = GaussianRng::new(2);
    let mut flat = synthetic_scan(&mut rng, &velocity, 50, 0, 0.0);
    for p in &mut flat {
        p.position.z = 0.0;
        p.doppler = -p.position.normalize().dot(&velocity);
    }
    assert_eq!(estimate_ego_velocity(&flat, &config, 0), Err(RansacError::DegenerateGeometry));

    // Nearly flat (1e-4 rad): samples pass only with the determinant test off, and
    // then the inlier set is ill-conditioned.
    for p in &mut flat {
        p.position.z = 1e-4 * p.position.norm() * (p.position.y.signum());
        p.doppler = -p.position.normalize().dot(&velocity);
    }
    assert_eq!(estimate_ego_velocity(&flat, &config, 0), Err(RansacError::DegenerateGeometry));
    let lax = RansacConfig { min_sample_determinant: 0.0, ..Default::default() };
    assert!(matches!(estimate_ego_velocity(&flat, &lax, 0), Err(RansacError::IllConditioned { .. })));
}

#[test]
fn mostly_outliers_gives_too_few_inliers() {
    let mut rng = GaussianRng::new(4);
    // Every point an outlier with an independent offset: no consensus beyond chance.
    let points = synthetic_scan(&mut rng, &Vector3::x(), 12, 12, 0.0);
    let config = RansacConfig { inlier_threshold_m_s: 0.01, ..Default::default() };
    assert!(matches!(estimate_ego_velocity(&points, &config, 0), Err(RansacError::TooFewInliers { .. })));
}

/// Release timing probe: `cargo test -p rio-estimator --release --test doppler_ransac -- --ignored --nocapture`.
#[test]
#[ignore]
fn timing_100_points() {
    let mut rng = GaussianRng::new(21);
    let scans: Vec<_> =
        (0..200).map(|_| synthetic_scan(&mut rng, &Vector3::new(1.0, -0.5, 0.2), 100, 30, 0.03)).collect();
    let config = RansacConfig::default();
    let mut samples = Vec::new();
    for round in 0..20 {
        let start = std::time::Instant::now();
        for (k, scan) in scans.iter().enumerate() {
            std::hint::black_box(estimate_ego_velocity(scan, &config, (round * 1000 + k) as u64).unwrap());
        }
        samples.push(start.elapsed().as_secs_f64() / scans.len() as f64);
    }
    samples.sort_by(f64::total_cmp);
    println!(
        "RANSAC, 100 points, 30 % outliers, {} hypotheses: median {:.1} us, min {:.1} us",
        config.iteration_count(),
        samples[samples.len() / 2] * 1e6,
        samples[0] * 1e6
    );
}

fn cases() -> u32 {
    if std::env::var("CI").is_ok() {
        32
    } else {
        256
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Noise-free scans with up to 30 % outliers: the velocity and the inlier set are
    /// recovered exactly (p = 1 − 1e-9 makes a missed clean sample negligible).
    #[test]
    fn recovers_random_velocities_and_point_sets(
        vx in -5.0..5.0f64, vy in -5.0..5.0f64, vz in -5.0..5.0f64,
        n in 10usize..150, outlier_percent in 0usize..30, scan_seed: u64, ransac_seed: u64,
    ) {
        let velocity = Vector3::new(vx, vy, vz);
        let outliers = n * outlier_percent / 100;
        let mut rng = GaussianRng::new(scan_seed);
        let points = synthetic_scan(&mut rng, &velocity, n, outliers, 0.0);
        let config = RansacConfig { success_probability: 1.0 - 1e-9, max_iterations: 1000, ..Default::default() };
        let estimate = estimate_ego_velocity(&points, &config, ransac_seed).unwrap();
        prop_assert!((estimate.velocity - velocity).norm() < 1e-9, "{} vs {}", estimate.velocity, velocity);
        prop_assert_eq!(estimate.inliers, (outliers..n).collect::<Vec<_>>());
        prop_assert!(estimate.covariance.iter().all(|x| x.is_finite()));
    }

    /// Arbitrary (possibly garbage) inputs never panic and never return NaN.
    #[test]
    fn arbitrary_points_never_panic_or_give_nan(
        raw in proptest::collection::vec((-20.0..20.0f64, -20.0..20.0f64, -20.0..20.0f64, -10.0..10.0f64), 0..40),
        seed: u64,
    ) {
        let points: Vec<_> = raw
            .iter()
            .map(|&(x, y, z, d)| RadarPoint { position: Vector3::new(x, y, z), doppler: d, intensity: None })
            .collect();
        if let Ok(e) = estimate_ego_velocity(&points, &RansacConfig::default(), seed) {
            prop_assert!(e.velocity.iter().chain(e.covariance.iter()).all(|x| x.is_finite()));
            prop_assert!(e.inliers.len() >= 6);
        }
    }
}
