//! Tests of `evaluate` as a whole: hand-computed cases, a consistent estimator's NEES, bad input.

use super::*;
use eskf::{so3, Time};
use nalgebra::{Matrix3, UnitQuaternion};

/// A tiny deterministic normal generator (splitmix64 + Box-Muller), so the test needs no crate.
struct Normal(u64);

impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sample(&mut self) -> f64 {
        let u1 = self.uniform().max(1e-300);
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    fn vec3(&mut self) -> Vector3<f64> {
        Vector3::new(self.sample(), self.sample(), self.sample())
    }
}

fn pose(t: f64, p: [f64; 3], yaw: f64) -> StampedPose {
    StampedPose {
        t: Time::from_secs_f64(t),
        position: Vector3::from(p),
        orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
    }
}

fn circle(n: usize) -> Vec<StampedPose> {
    (0..n)
        .map(|i| {
            let s = i as f64 * 0.05;
            pose(s, [2.0 * s.cos(), 2.0 * s.sin(), 1.0 + 0.2 * s.sin()], s + 1.57)
        })
        .collect()
}

#[test]
fn hand_computed_mae_drift_and_ate() {
    // Truth along x, 1 m steps; the estimate errs by (0.1, -0.2, 0), (0, 0.4, 0.3), (-0.3, 0, -0.3).
    let truth = vec![pose(0.0, [0.0; 3], 0.0), pose(1.0, [1.0, 0.0, 0.0], 0.0), pose(2.0, [2.0, 0.0, 0.0], 0.0)];
    let est =
        vec![pose(0.004, [0.1, -0.2, 0.0], 0.0), pose(1.0, [1.0, 0.4, 0.3], 0.0), pose(1.992, [1.7, 0.0, -0.3], 0.0)];
    let m = evaluate(&est, &truth, &EvalOptions::default()).unwrap();
    assert_eq!(m.pairs, 3);
    assert_eq!(m.distance_m, 2.0);
    assert!((m.mae_x_m - 0.4 / 3.0).abs() < 1e-15 && (m.mae_y_m - 0.2).abs() < 1e-15);
    let norm = ((0.4f64 / 3.0).powi(2) + 0.04 + 0.04).sqrt();
    assert!((m.mae_norm_m - norm).abs() < 1e-15);
    let final_err = 0.18f64.sqrt();
    assert!((m.final_error_m - final_err).abs() < 1e-15);
    assert!((m.final_drift_percent.unwrap() - 100.0 * final_err / 2.0).abs() < 1e-12);
    assert!((m.ate_rmse_m - (0.48f64 / 3.0).sqrt()).abs() < 1e-15);
    assert!(m.ate_rmse_se3_m <= m.ate_rmse_m && m.ate_rmse_4dof_m <= m.ate_rmse_m + 1e-15);
    assert!(m.nees_position_mean.is_none() && m.calibration_rotation_error_deg.is_none());
}

#[test]
fn alignment_removes_a_known_offset_through_evaluate() {
    let truth = circle(200);
    let yaw_offset = Isometry3::new(Vector3::new(0.4, -1.0, 0.2), Vector3::new(0.0, 0.0, 0.7));
    let full_offset = Isometry3::new(Vector3::new(0.4, -1.0, 0.2), Vector3::new(0.1, -0.05, 0.7));
    for (offset, four_dof_exact) in [(yaw_offset, true), (full_offset, false)] {
        let est: Vec<_> = truth
            .iter()
            .map(|p| {
                let moved = offset * isometry(p);
                StampedPose { t: p.t, position: moved.translation.vector, orientation: moved.rotation }
            })
            .collect();
        let m = evaluate(&est, &truth, &EvalOptions::default()).unwrap();
        assert!(m.ate_rmse_m > 0.5);
        assert!(m.ate_rmse_se3_m < 1e-12, "{}", m.ate_rmse_se3_m);
        assert_eq!(m.ate_rmse_4dof_m < 1e-12, four_dof_exact, "{}", m.ate_rmse_4dof_m);
        // RPE does not see a global offset.
        assert!(m.rpe.iter().all(|r| r.translation_rmse_m < 1e-9));
    }
}

#[test]
fn nees_of_a_consistent_estimator_is_about_3_with_95_percent_inside() {
    let truth = circle(4000);
    let mut rng = Normal(7);
    let l_p = Matrix3::new(0.05, 0.0, 0.0, 0.01, 0.03, 0.0, -0.02, 0.005, 0.08);
    let sig_r = [0.01, 0.02, 0.005];
    let (mut est, mut cov) = (Vec::new(), Vec::new());
    for p in &truth {
        // Errors drawn from the stated covariances: P = L Lᵀ and a diagonal orientation.
        let dp = l_p * rng.vec3();
        let dr = rng.vec3().component_mul(&Vector3::from(sig_r));
        est.push(StampedPose { t: p.t, position: p.position + dp, orientation: p.orientation * so3::exp(&dr) });
        let c = PoseCovariance::from_sigmas([1.0; 3], sig_r);
        cov.push(PoseCovariance { position: l_p * l_p.transpose(), ..c });
    }
    let m = evaluate_with_covariances(&est, &truth, &cov, &EvalOptions::default()).unwrap();
    for (mean, share) in [
        (m.nees_position_mean.unwrap(), m.nees_position_in_95.unwrap()),
        (m.nees_orientation_mean.unwrap(), m.nees_orientation_in_95.unwrap()),
    ] {
        // 4000 samples: the mean's sd is sqrt(6/4000) = 0.04, the share's 0.0034.
        assert!((mean - 3.0).abs() < 0.15, "mean {mean}");
        assert!((share - 0.95).abs() < 0.015, "share {share}");
    }
    // An overconfident estimator (covariance 4x too small) is flagged.
    let tight: Vec<_> =
        cov.iter().map(|c| PoseCovariance { position: c.position / 4.0, orientation: c.orientation / 4.0 }).collect();
    let m = evaluate_with_covariances(&est, &truth, &tight, &EvalOptions::default()).unwrap();
    assert!(m.nees_position_mean.unwrap() > 10.0 && m.nees_position_in_95.unwrap() < 0.8);
}

#[test]
fn calibration_and_timing_are_reported() {
    let truth = circle(20);
    let cal_true = Extrinsics::identity();
    let cal_est = Extrinsics { translation: Vector3::new(0.0, 0.0, 0.02), ..cal_true };
    let options = EvalOptions {
        calibration: Some((cal_est, cal_true)),
        timing: Timing {
            imu_propagation_us: Some(Spread { median: 4.6, p90: 5.0, p99: 9.0 }),
            radar_scan_ms: Some(Spread { median: 0.24, p90: 0.3, p99: 0.5 }),
            realtime_factor: Some(200.0),
        },
        ..EvalOptions::default()
    };
    let m = evaluate(&truth, &truth, &options).unwrap();
    assert!((m.calibration_translation_error_m.unwrap() - 0.02).abs() < 1e-15);
    assert_eq!(m.calibration_rotation_error_deg, Some(0.0));
    assert_eq!(m.calibration_nees, None, "no σ given");
    let sigmas = Some((Vector3::repeat(0.01), Vector3::repeat(0.01)));
    let with_sigmas = evaluate(&truth, &truth, &EvalOptions { calibration_sigmas: sigmas, ..options.clone() }).unwrap();
    assert!((with_sigmas.calibration_nees.unwrap() - 4.0).abs() < 1e-9, "(2 cm / 1 cm)²");
    assert_eq!((m.imu_propagation_us.map(|t| t.median), m.realtime_factor), (Some(4.6), Some(200.0)));
    let table = format_table(&m);
    assert!(table.contains("ATE RMSE (SE(3))") && table.contains("extrinsics error"));
    assert!(table.contains("IMU propagation") && table.contains("p99 0.500"), "{table}");
}

#[test]
fn serialized_keys_include_the_required_ones() {
    let truth = circle(20);
    let m = evaluate(&truth, &truth, &EvalOptions::default()).unwrap();
    // toml leaves out `None`s; JSON (serde_json) writes them as null under the same names.
    let text = toml::to_string(&m).unwrap();
    for key in ["distance_m", "mae_norm_m", "final_drift_percent", "ate_rmse_m", "ate_rmse_se3_m", "ate_rmse_4dof_m"] {
        assert!(text.contains(&format!("{key} =")), "{key} missing in\n{text}");
    }
}

#[test]
fn bad_input_gives_clear_errors() {
    let truth = circle(20);
    let o = EvalOptions::default();
    assert_eq!(evaluate(&[], &truth, &o), Err(EvalError::Empty("estimate")));
    assert_eq!(evaluate(&truth, &[], &o), Err(EvalError::Empty("truth")));
    let late: Vec<_> = truth.iter().map(|p| StampedPose { t: p.t.plus_seconds(100.0), ..*p }).collect();
    assert!(matches!(evaluate(&late, &truth, &o), Err(EvalError::NoOverlap { .. })));
    let mut nan = truth.clone();
    nan[5].position.y = f64::NAN;
    assert_eq!(evaluate(&nan, &truth, &o), Err(EvalError::NonFinite { which: "estimate", index: 5 }));
    let mut nan_q = truth.clone();
    nan_q[3].orientation = UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f64::NAN, 0.0, 0.0, 0.0));
    assert_eq!(evaluate(&truth, &nan_q, &o), Err(EvalError::NonFinite { which: "truth", index: 3 }));
    let mut unsorted = truth.clone();
    unsorted.swap(2, 3);
    assert_eq!(evaluate(&unsorted, &truth, &o), Err(EvalError::NotSorted { which: "estimate", index: 3 }));
    assert!(matches!(evaluate(&truth[..2], &truth, &o), Err(EvalError::TooFewPairs { got: 2, .. })));
    let bad = EvalOptions { max_time_diff_s: f64::NAN, ..EvalOptions::default() };
    assert!(matches!(evaluate(&truth, &truth, &bad), Err(EvalError::InvalidOption(_))));
    let bad = EvalOptions { rpe_deltas_m: vec![0.0], ..EvalOptions::default() };
    assert!(matches!(evaluate(&truth, &truth, &bad), Err(EvalError::InvalidOption(_))));
    let cov = vec![PoseCovariance::from_sigmas([0.1; 3], [0.01; 3]); 19];
    assert!(matches!(evaluate_with_covariances(&truth, &truth, &cov, &o), Err(EvalError::CovarianceLength { .. })));
    let mut cov = vec![PoseCovariance::from_sigmas([0.1; 3], [0.01; 3]); 20];
    cov[4].orientation = Matrix3::zeros();
    assert_eq!(
        evaluate_with_covariances(&truth, &truth, &cov, &o),
        Err(EvalError::CovarianceNotPositiveDefinite { which: "orientation", index: 4 })
    );
    // Every error message is a readable sentence.
    assert!(EvalError::NoOverlap { max_diff_s: 0.01 }.to_string().contains("0.01 s"));
}
