//! Doppler ambiguity: a low-cost radar configuration aliases radial velocities
//! beyond its unambiguous maximum `v_max`, reporting
//! `measured = wrap(true)` in `[−v_max, v_max)` with period `2 v_max`.
//!
//! Policy: each measured value is moved to the alias nearest the Doppler predicted
//! from the predicted ego-velocity (`−u · v_R`, docs/conventions.md),
//! `unwrapped = measured + 2 v_max k` with `k = round((predicted − measured) / 2 v_max)`.
//! Afterwards `|unwrapped − predicted| ≤ v_max`. This is right whenever the true
//! Doppler is within `v_max` of the prediction; when the prediction's uncertainty
//! (plus the point's own motion, for a moving target) is comparable to `v_max`, the
//! neighbouring alias is as plausible and the choice cannot be trusted. Points whose
//! unwrapped value lies within `boundary_margin_m_s` of that `±v_max` limit are then
//! rejected rather than guessed; choose the margin as about 3 σ of the predicted
//! Doppler.

use nalgebra::Vector3;
use sensors::data::RadarPoint;
use serde::{Deserialize, Serialize};

/// Doppler aliasing of the radar configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct DopplerUnwrapConfig {
    /// Unambiguous maximum radial velocity `v_max`, m/s: measured Dopplers lie in
    /// `[−v_max, v_max)`. None (the default): the radar does not alias and points
    /// pass unchanged.
    pub unambiguous_velocity_m_s: Option<f64>,
    /// Points whose unwrapped Doppler is farther than `v_max − boundary_margin_m_s` from
    /// the prediction are rejected as ambiguous, m/s. 0 (the default) rejects none.
    /// Must be in `[0, v_max]`.
    pub boundary_margin_m_s: f64,
}

impl Default for DopplerUnwrapConfig {
    fn default() -> Self {
        DopplerUnwrapConfig { unambiguous_velocity_m_s: None, boundary_margin_m_s: 0.0 }
    }
}

/// Why a configuration or a prediction cannot be used.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DopplerUnwrapError {
    #[error("unambiguous velocity must be finite and positive, got {0} m/s")]
    UnambiguousVelocity(f64),
    #[error("boundary margin must be within [0, v_max], got {0} m/s")]
    BoundaryMargin(f64),
    #[error("predicted radar velocity is not finite")]
    NonFinitePrediction,
}

impl DopplerUnwrapConfig {
    pub fn validate(&self) -> Result<(), DopplerUnwrapError> {
        let Some(v_max) = self.unambiguous_velocity_m_s else {
            return Ok(());
        };
        if !(v_max.is_finite() && v_max > 0.0) {
            return Err(DopplerUnwrapError::UnambiguousVelocity(v_max));
        }
        if !(0.0..=v_max).contains(&self.boundary_margin_m_s) {
            return Err(DopplerUnwrapError::BoundaryMargin(self.boundary_margin_m_s));
        }
        Ok(())
    }
}

/// What the radar reports for a true radial velocity: `true_doppler` wrapped into
/// `[−v_max, v_max)`. `v_max` must be positive and finite.
/// Values already in the band are returned unchanged (exactly); non-finite inputs
/// give NaN.
pub fn wrap_doppler(true_doppler: f64, v_max: f64) -> f64 {
    if (-v_max..v_max).contains(&true_doppler) {
        return true_doppler;
    }
    let period = 2.0 * v_max;
    let wrapped = (true_doppler + v_max).rem_euclid(period) - v_max;
    // rem_euclid may round up to exactly `period` for tiny negative inputs.
    if wrapped >= v_max {
        wrapped - period
    } else {
        wrapped
    }
}

/// The alias of `measured` nearest `predicted` (ties, at exactly `v_max` away, go to
/// the larger alias index in magnitude, as `f64::round` does).
pub fn unwrap_doppler(measured: f64, predicted: f64, v_max: f64) -> f64 {
    let period = 2.0 * v_max;
    let k = ((predicted - measured) / period).round();
    measured + k * period
}

/// Doppler of a static point at `position` (radar frame) seen by a radar moving with
/// `radar_velocity` (radar frame): `−u · v_R`. None at the origin (no direction).
pub fn predicted_doppler(position: &Vector3<f64>, radar_velocity: &Vector3<f64>) -> Option<f64> {
    let range = position.norm();
    (range > 0.0 && range.is_finite()).then(|| -position.dot(radar_velocity) / range)
}

/// Points of a scan with their Doppler unwrapped, and what happened to the others.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct UnwrappedPoints {
    /// Kept points, input order, `doppler` replaced by the unwrapped value.
    pub points: Vec<RadarPoint>,
    /// Index of each kept point in the input.
    pub source_indices: Vec<usize>,
    pub counts: UnwrapCounts,
}

/// `input == kept + near_boundary + invalid`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct UnwrapCounts {
    pub input: usize,
    pub kept: usize,
    /// Kept points moved to another alias than the measured one (`k ≠ 0`).
    pub realiased: usize,
    /// Rejected: within `boundary_margin_m_s` of the ambiguity limit.
    pub near_boundary: usize,
    /// Rejected: non-finite Doppler or position, or a point at the origin.
    pub invalid: usize,
}

/// Unwraps every point's Doppler against the Doppler predicted from the predicted
/// radar velocity (radar frame, m/s). With `unambiguous_velocity_m_s: None` only
/// invalid points are dropped and Dopplers are unchanged.
pub fn unwrap_points(
    points: &[RadarPoint],
    predicted_radar_velocity: &Vector3<f64>,
    config: &DopplerUnwrapConfig,
) -> Result<UnwrappedPoints, DopplerUnwrapError> {
    config.validate()?;
    if !predicted_radar_velocity.iter().all(|c| c.is_finite()) {
        return Err(DopplerUnwrapError::NonFinitePrediction);
    }
    let mut out = UnwrappedPoints {
        points: Vec::with_capacity(points.len()),
        source_indices: Vec::with_capacity(points.len()),
        counts: UnwrapCounts { input: points.len(), ..Default::default() },
    };
    for (index, point) in points.iter().enumerate() {
        let predicted = predicted_doppler(&point.position, predicted_radar_velocity);
        let (Some(predicted), true) = (predicted, point.doppler.is_finite()) else {
            out.counts.invalid += 1;
            continue;
        };
        let doppler = match config.unambiguous_velocity_m_s {
            None => point.doppler,
            Some(v_max) => {
                let unwrapped = unwrap_doppler(point.doppler, predicted, v_max);
                if config.boundary_margin_m_s > 0.0
                    && (unwrapped - predicted).abs() > v_max - config.boundary_margin_m_s
                {
                    out.counts.near_boundary += 1;
                    continue;
                }
                if unwrapped != point.doppler {
                    out.counts.realiased += 1;
                }
                unwrapped
            }
        };
        out.points.push(RadarPoint { doppler, ..*point });
        out.source_indices.push(index);
    }
    out.counts.kept = out.points.len();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    const V_MAX: f64 = 1.5;

    #[test]
    fn wrap_lands_in_half_open_band() {
        for &(truth, expected) in &[
            (0.0, 0.0),
            (1.25, 1.25),
            (1.5, -1.5),
            (-1.5, -1.5),
            (1.75, -1.25),
            (-1.75, 1.25),
            (3.0, 0.0),
            (4.5, -1.5),
            (-4.5, -1.5),
            (10.25, 1.25),
        ] {
            assert_eq!(wrap_doppler(truth, V_MAX), expected, "wrap({truth})");
        }
        for i in -2000..2000 {
            let w = wrap_doppler(i as f64 * 0.0137 + 1e-17, V_MAX);
            assert!((-V_MAX..V_MAX).contains(&w), "{w}");
        }
        assert_eq!(wrap_doppler(-1e-17, V_MAX), -1e-17);
    }

    #[test]
    fn exact_round_trip_over_several_periods() {
        // Dyadic velocities and period 3 keep every operation exact.
        for i in -4096..=4096 {
            let truth = i as f64 / 256.0; // ±16 m/s: more than five periods each way
            let measured = wrap_doppler(truth, V_MAX);
            for offset in [-1.25, -0.5, 0.0, 0.5, 1.25] {
                assert_eq!(unwrap_doppler(measured, truth + offset, V_MAX), truth, "truth {truth} offset {offset}");
            }
        }
    }

    #[test]
    fn round_trip_with_non_dyadic_values() {
        for i in 0..1000 {
            let truth = -40.0 + i as f64 * 0.0813;
            let measured = wrap_doppler(truth, 1.23);
            let back = unwrap_doppler(measured, truth + 0.9, 1.23);
            assert!((back - truth).abs() < 1e-12, "{truth} -> {back}");
        }
    }

    #[test]
    fn prediction_more_than_v_max_off_picks_the_wrong_alias() {
        // The documented limit: an error beyond v_max moves the result by one period.
        let measured = wrap_doppler(2.0, V_MAX);
        assert_eq!(unwrap_doppler(measured, 2.0 - 1.75, V_MAX), -1.0);
    }

    #[test]
    fn predicted_doppler_follows_the_convention() {
        let v = Vector3::new(1.0, 0.0, 0.0);
        assert_eq!(predicted_doppler(&Vector3::new(2.0, 0.0, 0.0), &v), Some(-1.0));
        assert_eq!(predicted_doppler(&Vector3::new(-2.0, 0.0, 0.0), &v), Some(1.0));
        assert_eq!(predicted_doppler(&Vector3::zeros(), &v), None);
    }

    fn scan(truths: &[(Vector3<f64>, f64)]) -> Vec<RadarPoint> {
        truths.iter().map(|&(position, doppler)| RadarPoint { position, doppler, intensity: Some(7.0) }).collect()
    }

    #[test]
    fn scan_is_unwrapped_against_the_predicted_velocity() {
        let v_true = Vector3::new(4.0, -1.0, 0.5);
        let directions = [Vector3::new(1.0, 0.0, 0.0), Vector3::new(1.0, 0.5, 0.1), Vector3::new(1.0, -0.5, -0.2)];
        let truths: Vec<_> = directions.iter().map(|d| (d * 3.0, predicted_doppler(d, &v_true).unwrap())).collect();
        let measured: Vec<_> = truths.iter().map(|&(p, d)| (p, wrap_doppler(d, V_MAX))).collect();
        let config = DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(V_MAX), boundary_margin_m_s: 0.2 };
        let v_pred = v_true + Vector3::new(0.3, 0.2, -0.1);
        let out = unwrap_points(&scan(&measured), &v_pred, &config).unwrap();
        assert_eq!(out.counts, UnwrapCounts { input: 3, kept: 3, realiased: 3, near_boundary: 0, invalid: 0 });
        assert_eq!(out.source_indices, vec![0, 1, 2]);
        for (p, (_, truth)) in out.points.iter().zip(&truths) {
            assert!((p.doppler - truth).abs() < 1e-12, "{} vs {truth}", p.doppler);
            assert_eq!(p.intensity, Some(7.0));
        }
    }

    #[test]
    fn points_near_the_ambiguity_limit_are_rejected_only_with_a_margin() {
        let position = Vector3::new(2.0, 0.0, 0.0);
        // Predicted Doppler 0; measured 1.4 is 1.4 m/s from the prediction (limit 1.5).
        let points = scan(&[(position, 1.4), (position, 0.5), (Vector3::zeros(), 0.0), (position, f64::NAN)]);
        let with_margin = DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(V_MAX), boundary_margin_m_s: 0.2 };
        let out = unwrap_points(&points, &Vector3::zeros(), &with_margin).unwrap();
        assert_eq!(out.counts, UnwrapCounts { input: 4, kept: 1, realiased: 0, near_boundary: 1, invalid: 2 });
        assert_eq!(out.source_indices, vec![1]);
        let without = DopplerUnwrapConfig { boundary_margin_m_s: 0.0, ..with_margin };
        assert_eq!(unwrap_points(&points, &Vector3::zeros(), &without).unwrap().counts.kept, 2);
    }

    #[test]
    fn no_aliasing_passes_dopplers_unchanged() {
        let points = scan(&[(Vector3::new(1.0, 1.0, 0.0), 7.25)]);
        let out = unwrap_points(&points, &Vector3::zeros(), &DopplerUnwrapConfig::default()).unwrap();
        assert_eq!(out.points, points);
    }

    #[test]
    fn bad_configs_and_predictions_are_errors() {
        let p = scan(&[(Vector3::new(1.0, 0.0, 0.0), 0.0)]);
        for config in [
            DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(0.0), boundary_margin_m_s: 0.0 },
            DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(f64::NAN), boundary_margin_m_s: 0.0 },
            DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(1.0), boundary_margin_m_s: 1.5 },
            DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(1.0), boundary_margin_m_s: -0.1 },
        ] {
            assert!(unwrap_points(&p, &Vector3::zeros(), &config).is_err(), "{config:?}");
        }
        let config = DopplerUnwrapConfig { unambiguous_velocity_m_s: Some(1.0), boundary_margin_m_s: 0.0 };
        assert_eq!(
            unwrap_points(&p, &Vector3::new(f64::NAN, 0.0, 0.0), &config),
            Err(DopplerUnwrapError::NonFinitePrediction)
        );
    }
}
