//! A short human-readable table of [`Metrics`].

use super::Metrics;
use std::fmt::Write;

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or_else(|| "-".to_string(), |x| format!("{x:.digits$}"))
}

/// The metrics as a few aligned lines (for a terminal or a report).
pub fn format_table(m: &Metrics) -> String {
    let mut s = String::new();
    // Writing into a String cannot fail; the results are ignored for that reason.
    let _ = writeln!(s, "  evaluated {} poses over {:.1} s, {:.2} m", m.pairs, m.duration_s, m.distance_m);
    let _ = writeln!(
        s,
        "    norm of MAE (eq. 8)   {:>8.3} m    (x {:.3}, y {:.3}, z {:.3})",
        m.mae_norm_m, m.mae_x_m, m.mae_y_m, m.mae_z_m
    );
    let _ = writeln!(
        s,
        "    final drift           {:>8.3} m    {} % of distance",
        m.final_error_m,
        opt(m.final_drift_percent, 2)
    );
    let _ = writeln!(s, "    ATE RMSE (no align)   {:>8.3} m", m.ate_rmse_m);
    let _ = writeln!(s, "    ATE RMSE (SE(3))      {:>8.3} m", m.ate_rmse_se3_m);
    let _ = writeln!(s, "    ATE RMSE (4-DoF)      {:>8.3} m", m.ate_rmse_4dof_m);
    let _ = writeln!(s, "    orientation RMSE      {:>8.3} deg", m.orientation_rmse_deg);
    for r in &m.rpe {
        let _ = writeln!(
            s,
            "    RPE over {:>4.1} m       {:>8.2} %    {:.3} deg/m ({} segments)",
            r.delta_m, r.translation_percent, r.rotation_deg_per_m, r.segments
        );
    }
    if m.nees_position_mean.is_some() {
        let pct = |v: Option<f64>| opt(v.map(|x| 100.0 * x), 1);
        let _ = writeln!(
            s,
            "    NEES position         {:>8}      {} % in [{:.4}, {:.4}]",
            opt(m.nees_position_mean, 2),
            pct(m.nees_position_in_95),
            m.nees_bounds[0],
            m.nees_bounds[1]
        );
        let _ = writeln!(
            s,
            "    NEES orientation      {:>8}      {} % in bounds",
            opt(m.nees_orientation_mean, 2),
            pct(m.nees_orientation_in_95)
        );
    }
    if m.calibration_translation_error_m.is_some() {
        let _ = writeln!(
            s,
            "    extrinsics error      {:>8} m    {} deg",
            opt(m.calibration_translation_error_m, 3),
            opt(m.calibration_rotation_error_deg, 2)
        );
    }
    if let Some(imu) = &m.imu_propagation_us {
        let _ = writeln!(s, "    IMU propagation       {}", imu.describe("us", 2));
    }
    if let Some(scan) = &m.radar_scan_ms {
        let _ = writeln!(s, "    radar scan            {}", scan.describe("ms", 3));
    }
    if let Some(factor) = m.realtime_factor {
        let _ = writeln!(s, "    real-time factor      {factor:>8.0}x");
    }
    s
}
