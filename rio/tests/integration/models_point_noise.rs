//! The shared point covariance and the extrinsics helper.

use crate::models_support::*;
use eskf::strategies::vector3;
use eskf::Filter;
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use rio::models::{spherical_point_covariance, Calibration, PointNoise, RadarExtrinsics, SphericalSigmas};

/// Σ = J diag(σ²) Jᵀ with J the numerical Jacobian of the spherical-to-Cartesian map.
#[test]
fn spherical_covariance_matches_the_numerical_jacobian() {
    let strategy = (0.3..10.0f64, -3.1..3.1f64, -1.5..1.5f64, 0.001..0.2f64, 0.001..0.1f64, 0.001..0.1f64);
    check_all(strategy, |(range, az, el, s_r, s_a, s_e)| {
        let h = 1e-6;
        let col = |d: [f64; 3]| {
            (spherical(range + d[0] * h, az + d[1] * h, el + d[2] * h)
                - spherical(range - d[0] * h, az - d[1] * h, el - d[2] * h))
                / (2.0 * h)
        };
        let j = Matrix3::from_columns(&[col([1.0, 0.0, 0.0]), col([0.0, 1.0, 0.0]), col([0.0, 0.0, 1.0])]);
        let expected = j * Matrix3::from_diagonal(&Vector3::new(s_r * s_r, s_a * s_a, s_e * s_e)) * j.transpose();
        let sigmas = SphericalSigmas { range: s_r, azimuth: s_a, elevation: s_e };
        let cov = spherical_point_covariance(&spherical(range, az, el), &sigmas).unwrap();
        prop_assert!((cov - expected).amax() < 1e-8, "{cov} vs {expected}");
        // Along the line of sight the variance is the range variance.
        let u = spherical(1.0, az, el);
        prop_assert!(((u.transpose() * cov * u)[(0, 0)] - s_r * s_r).abs() < 1e-12);
        Ok(None)
    });
}

#[test]
fn isotropic_and_degenerate_covariances() {
    let iso = PointNoise::Isotropic { sigma: 0.1 };
    assert!((iso.covariance(&Vector3::zeros()).unwrap() - Matrix3::identity() * 0.01).amax() < 1e-15);
    let sph = PointNoise::Spherical(SphericalSigmas { range: 0.1, azimuth: 0.01, elevation: 0.01 });
    assert!(sph.covariance(&Vector3::zeros()).is_err());
    assert!(sph.covariance(&Vector3::new(f64::INFINITY, 0.0, 0.0)).is_err());
    // Straight up: azimuth is undefined but the covariance is finite.
    assert!(sph.covariance(&Vector3::z()).unwrap().iter().all(|x| x.is_finite()));
}

#[test]
fn extrinsics_estimated_or_fixed() {
    check_all((extrinsics(), vector3(1.0)), |(ext, _)| {
        let mut f = Filter::new();
        let fixed = RadarExtrinsics::add_to(&mut f, &ext, Calibration::Fixed).unwrap();
        prop_assert_eq!(f.state().dim(), 0);
        prop_assert_eq!(fixed.read(f.state()).unwrap(), ext);
        let est = RadarExtrinsics::add_to(
            &mut f,
            &ext,
            Calibration::Estimated { translation_sigma: 0.05, rotation_sigma: 0.02 },
        )
        .unwrap();
        prop_assert_eq!(f.state().dim(), 6);
        prop_assert!((f.sigmas(est.rotation).unwrap()[2] - 0.02).abs() < 1e-15);
        prop_assert_eq!(est.all().len(), 2);
        Ok(None)
    });
}
