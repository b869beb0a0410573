//! The figures of a flown mission: the paper's table I (distance, norm of the MAE, final
//! drift; docs/evaluation.md) for the estimator, and the controller's tracking error.

use super::error::FlyError;
use super::flight::FlightResult;
use super::mission::Phase;
use eskf::Time;
use rio_eval::{evaluate, EvalOptions};
use sensors::StampedPose;
use serde::Serialize;

/// One mission's row of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MissionMetrics {
    pub seed: u64,
    pub outcome: String,
    pub completed: bool,
    /// Flight time evaluated (estimator start to the end), s.
    pub duration_s: f64,
    /// True path length, m.
    pub distance_m: f64,
    /// Estimate against truth, at every IMU sample (the output the controller used).
    pub mae_x_m: f64,
    pub mae_y_m: f64,
    pub mae_z_m: f64,
    pub mae_norm_m: f64,
    pub final_error_m: f64,
    pub final_drift_percent: Option<f64>,
    pub ate_rmse_m: f64,
    /// Controller tracking while following the waypoints (take-off to the landing approach):
    /// the true position against the setpoint (what an outside observer sees) ...
    pub tracking_true_rmse_m: f64,
    pub tracking_true_max_m: f64,
    /// ... and the estimate against the setpoint (what the controller itself achieves).
    pub tracking_estimate_rmse_m: f64,
    pub tracking_estimate_max_m: f64,
    /// Horizontal distance of the true landing spot from the start, m.
    pub landing_offset_m: f64,
    pub touchdown_speed_m_s: Option<f64>,
    pub max_tilt_deg: f64,
    pub scans_generated: usize,
    pub scans_dropped_random: usize,
    pub scans_dropped_burst: usize,
    pub scans_too_late: usize,
    pub scans_fused: usize,
    /// Share of the scans generated that never reached the filter, %.
    pub scans_lost_percent: f64,
    pub imu_interval_min_ms: f64,
    pub imu_interval_max_ms: f64,
    pub max_delivery_delay_ms: f64,
    pub wall_s: f64,
}

fn rms_and_max(errors: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut n, mut sq, mut max) = (0usize, 0.0, 0.0f64);
    for e in errors {
        n += 1;
        sq += e * e;
        max = max.max(e);
    }
    if n == 0 {
        (0.0, 0.0)
    } else {
        ((sq / n as f64).sqrt(), max)
    }
}

/// The metrics of `flight`; `Err` if the estimator never produced an output.
pub fn mission_metrics(flight: &FlightResult) -> Result<MissionMetrics, FlyError> {
    let to_ns = |t: f64| Time((t * 1e9).round() as i64);
    let (mut est, mut truth) = (Vec::new(), Vec::new());
    for r in &flight.log {
        if let Some(e) = r.estimate {
            est.push(StampedPose { t: e.t, position: e.state.p, orientation: e.state.q });
            truth.push(StampedPose { t: to_ns(r.t), position: r.true_p, orientation: r.true_q });
        }
    }
    let m = evaluate(&est, &truth, &EvalOptions { rpe_deltas_m: vec![], ..EvalOptions::default() })?;
    let flying: Vec<_> = flight.log.iter().filter(|r| r.phase == Phase::Flying).collect();
    let (true_rmse, true_max) = rms_and_max(flying.iter().map(|r| (r.true_p - r.setpoint.p).norm()));
    let (est_rmse, est_max) =
        rms_and_max(flying.iter().filter_map(|r| r.estimate.map(|e| (e.state.p - r.setpoint.p).norm())));
    let s = &flight.stats;
    let start = flight.mission.waypoints[0].position;
    let landing_offset = flight.log.last().map_or(0.0, |r| (r.true_p - start).xy().norm());
    let lost = s.scans_generated.saturating_sub(s.scans_fused);
    Ok(MissionMetrics {
        seed: flight.seed,
        outcome: flight.outcome.describe(),
        completed: flight.outcome == super::flight::Outcome::Completed,
        duration_s: m.duration_s,
        distance_m: m.distance_m,
        mae_x_m: m.mae_x_m,
        mae_y_m: m.mae_y_m,
        mae_z_m: m.mae_z_m,
        mae_norm_m: m.mae_norm_m,
        final_error_m: m.final_error_m,
        final_drift_percent: m.final_drift_percent,
        ate_rmse_m: m.ate_rmse_m,
        tracking_true_rmse_m: true_rmse,
        tracking_true_max_m: true_max,
        tracking_estimate_rmse_m: est_rmse,
        tracking_estimate_max_m: est_max,
        landing_offset_m: landing_offset,
        touchdown_speed_m_s: s.touchdown_speed_m_s,
        max_tilt_deg: s.max_tilt_deg,
        scans_generated: s.scans_generated,
        scans_dropped_random: s.scans_dropped_random,
        scans_dropped_burst: s.scans_dropped_burst,
        scans_too_late: s.scans_too_late,
        scans_fused: s.scans_fused,
        scans_lost_percent: 100.0 * lost as f64 / s.scans_generated.max(1) as f64,
        imu_interval_min_ms: s.imu_interval_min_s * 1e3,
        imu_interval_max_ms: s.imu_interval_max_s * 1e3,
        max_delivery_delay_ms: s.max_delivery_delay_s * 1e3,
        wall_s: flight.wall_s,
    })
}

/// Table I of the paper for several missions, plus the tracking columns; a mean row when
/// there is more than one.
pub fn format_table(rows: &[MissionMetrics]) -> String {
    use std::fmt::Write;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "{:>7} {:>10} {:>10} {:>9} {:>12} {:>12} {:>9} {:>9}  outcome",
        "mission", "dist [m]", "MAE [m]", "drift %", "track true", "track est", "lost %", "tilt max"
    );
    let fmt_drift = |d: Option<f64>| d.map_or("-".to_string(), |d| format!("{d:.2}"));
    for (i, r) in rows.iter().enumerate() {
        let _ = writeln!(
            t,
            "{:>7} {:>10.2} {:>10.3} {:>9} {:>10.3} m {:>10.3} m {:>9.1} {:>7.1}°  {} (seed {})",
            i + 1,
            r.distance_m,
            r.mae_norm_m,
            fmt_drift(r.final_drift_percent),
            r.tracking_true_rmse_m,
            r.tracking_estimate_rmse_m,
            r.scans_lost_percent,
            r.max_tilt_deg,
            r.outcome,
            r.seed
        );
    }
    if rows.len() > 1 {
        let n = rows.len() as f64;
        let mean = |f: &dyn Fn(&MissionMetrics) -> f64| rows.iter().map(f).sum::<f64>() / n;
        let drifts: Vec<f64> = rows.iter().filter_map(|r| r.final_drift_percent).collect();
        let drift = (!drifts.is_empty()).then(|| drifts.iter().sum::<f64>() / drifts.len() as f64);
        let _ = writeln!(
            t,
            "{:>7} {:>10.2} {:>10.3} {:>9} {:>10.3} m {:>10.3} m {:>9.1} {:>7.1}°",
            "mean",
            mean(&|r| r.distance_m),
            mean(&|r| r.mae_norm_m),
            fmt_drift(drift),
            mean(&|r| r.tracking_true_rmse_m),
            mean(&|r| r.tracking_estimate_rmse_m),
            mean(&|r| r.scans_lost_percent),
            rows.iter().map(|r| r.max_tilt_deg).fold(0.0, f64::max)
        );
    }
    t
}
