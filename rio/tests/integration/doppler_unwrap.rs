//! Doppler unwrapping: exact round trips and the nearest-alias policy.

use nalgebra::Vector3;
use proptest::prelude::*;
use rio::doppler::unwrap::{predicted_doppler, unwrap_doppler, unwrap_points, wrap_doppler, DopplerUnwrapConfig};
use sensors::data::RadarPoint;

fn cases() -> u32 {
    if std::env::var("CI").is_ok() {
        32
    } else {
        256
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    /// Dyadic values (multiples of 2^-10) and v_max a multiple of 2^-4 keep every
    /// operation exact: wrap then unwrap returns the truth bit for bit, for true
    /// velocities up to ±40 m/s (more than ten periods at v_max = 1.5).
    #[test]
    fn exact_round_trip(truth_steps in -40_960i64..40_960, v_steps in 8i64..64, offset_fraction in -0.999..0.999f64) {
        let truth = truth_steps as f64 / 1024.0;
        let v_max = v_steps as f64 / 16.0;
        let measured = wrap_doppler(truth, v_max);
        prop_assert!((-v_max..v_max).contains(&measured));
        prop_assert_eq!(wrap_doppler(measured, v_max), measured);
        let predicted = truth + offset_fraction * v_max;
        prop_assert_eq!(unwrap_doppler(measured, predicted, v_max), truth);
    }

    /// Arbitrary reals: the result is an alias of the measurement within v_max of the prediction.
    #[test]
    fn nearest_alias(measured in -1.5..1.5f64, predicted in -60.0..60.0f64) {
        let v_max = 1.5;
        let u = unwrap_doppler(measured, predicted, v_max);
        prop_assert!((u - predicted).abs() <= v_max * (1.0 + 1e-12));
        let periods = (u - measured) / (2.0 * v_max);
        prop_assert!((periods - periods.round()).abs() < 1e-9);
    }

    /// A whole scan seen at high speed is restored when the prediction is within
    /// v_max minus the margin.
    #[test]
    fn scan_round_trip(vx in -12.0..12.0f64, vy in -4.0..4.0f64, vz in -4.0..4.0f64, ex in -0.3..0.3f64, ey in -0.3..0.3f64) {
        let v_max = 1.5;
        let velocity = Vector3::new(vx, vy, vz);
        let points: Vec<_> = (0..40)
            .map(|i| {
                let azimuth = (-60.0 + 3.0 * i as f64).to_radians();
                let elevation = (-15.0 + 0.75 * i as f64).to_radians();
                let u = Vector3::new(elevation.cos() * azimuth.cos(), elevation.cos() * azimuth.sin(), elevation.sin());
                let truth = predicted_doppler(&u, &velocity).unwrap();
                RadarPoint { position: u * 4.0, doppler: wrap_doppler(truth, v_max), intensity: None }
            })
            .collect();
        let config = DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(v_max), boundary_margin_m_s: 0.5 };
        let out = unwrap_points(&points, &(velocity + Vector3::new(ex, ey, 0.0)), &config).unwrap();
        prop_assert_eq!(out.counts.kept, 40);
        for p in &out.points {
            let truth = predicted_doppler(&p.position, &velocity).unwrap();
            prop_assert!((p.doppler - truth).abs() < 1e-9, "{} vs {}", p.doppler, truth);
        }
    }
}
