//! Per-scan point filtering: the field-of-view, range and intensity gates applied
//! to a radar scan before Doppler unwrapping, RANSAC and matching.
//!
//! Every rejected point is counted under exactly one reason, the first that fails in
//! the order non-finite, range, azimuth, elevation, intensity, so the counts add up to
//! the input size and the estimator can report why a scan lost its points.

use sensors::data::RadarPoint;
use serde::{Deserialize, Serialize};

/// Which points of a scan are kept. Angles are in the radar frame (x boresight,
/// y left, z up): azimuth = atan2(y, x), elevation = atan2(z, hypot(x, y)).
///
/// The defaults fit a TI AWR1843 indoors: its field of view is 120 deg in azimuth
/// and 30 deg in elevation; detections closer than 0.3 m are mostly antenna
/// coupling in the zero-Doppler bin, and beyond 10 m an indoor scan holds mostly
/// multipath ghosts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PointFilterConfig {
    /// Smallest accepted range (distance from the radar origin), metres. Default 0.3.
    pub min_range_m: f64,
    /// Largest accepted range, metres. Default 10.0.
    pub max_range_m: f64,
    /// Largest accepted |azimuth|, degrees, of the *measured* direction. Default 65.0:
    /// the AWR1843's ±60 deg field of view plus three of its 1.5 deg azimuth sigmas.
    /// (A gate at the field of view itself would cut the edge detections whose angular
    /// noise points outwards and keep those whose noise points inwards: a one-sided
    /// truncation of the direction noise that biases the Doppler velocity along the
    /// axis the scan spans least; docs/rio.md, "Where the error comes from".)
    /// Points behind the sensor (x < 0) have |azimuth| > 90 deg and fail this gate.
    pub max_abs_azimuth_deg: f64,
    /// Largest accepted |elevation|, degrees, of the measured direction. Default 25.0:
    /// the AWR1843's ±15 deg plus three of its 3 deg elevation sigmas (see the azimuth).
    pub max_abs_elevation_deg: f64,
    /// Smallest accepted intensity, in the driver's units (often dB SNR). Default
    /// None: no intensity gate. Applied only to points that carry an intensity;
    /// points without one are kept.
    pub min_intensity: Option<f64>,
    /// Move an angle gate out where the radar's static scene shows it sees wider: more
    /// than 5 % of its static detections beyond the gate (rio::doppler::field_of_view).
    /// The gate is then the scene's extent plus three configured angular σ. Default true.
    pub learn_field_of_view: bool,
}

impl Default for PointFilterConfig {
    fn default() -> Self {
        PointFilterConfig {
            min_range_m: 0.3,
            max_range_m: 10.0,
            max_abs_azimuth_deg: 65.0,
            max_abs_elevation_deg: 25.0,
            min_intensity: None,
            learn_field_of_view: true,
        }
    }
}

/// A configuration value that cannot describe a non-empty set of points.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PointFilterConfigError {
    #[error("range window [{min}, {max}] m is empty, negative or not finite")]
    RangeWindow { min: f64, max: f64 },
    #[error("angle limit {0} deg must be within [0, 180]")]
    AngleLimit(f64),
    #[error("minimum intensity must be finite, got {0}")]
    Intensity(f64),
}

impl PointFilterConfig {
    /// Checks the configuration once (at start-up) so that per-scan filtering can
    /// stay infallible. An invalid configuration still filters without panicking:
    /// NaN limits reject every point.
    pub fn validate(&self) -> Result<(), PointFilterConfigError> {
        let range_ok = self.min_range_m.is_finite()
            && self.min_range_m >= 0.0
            && !self.max_range_m.is_nan()
            && self.max_range_m >= self.min_range_m;
        if !range_ok {
            return Err(PointFilterConfigError::RangeWindow { min: self.min_range_m, max: self.max_range_m });
        }
        for limit in [self.max_abs_azimuth_deg, self.max_abs_elevation_deg] {
            if !(0.0..=180.0).contains(&limit) {
                return Err(PointFilterConfigError::AngleLimit(limit));
            }
        }
        match self.min_intensity {
            Some(i) if !i.is_finite() => Err(PointFilterConfigError::Intensity(i)),
            _ => Ok(()),
        }
    }
}

/// How many points of one scan were kept and why the others were dropped.
/// `input == kept + non_finite + out_of_range + outside_azimuth + outside_elevation + low_intensity`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PointFilterCounts {
    pub input: usize,
    pub kept: usize,
    /// Position, Doppler or a present intensity was NaN or infinite.
    pub non_finite: usize,
    /// Range outside [min_range_m, max_range_m], or exactly zero (no direction).
    pub out_of_range: usize,
    pub outside_azimuth: usize,
    pub outside_elevation: usize,
    /// Intensity present and below `min_intensity`.
    pub low_intensity: usize,
}

/// Why one point was dropped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointRejection {
    NonFinite,
    OutOfRange,
    OutsideAzimuth,
    OutsideElevation,
    LowIntensity,
}

/// The kept points of a scan, in input order, and the counts per reason.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FilteredPoints {
    pub points: Vec<RadarPoint>,
    /// The points dropped by the azimuth or elevation gate alone (finite, in range): what
    /// the radar measured beyond the gate, for a stage that learns where detections are
    /// (doppler::direction_prior).
    pub outside_angles: Vec<RadarPoint>,
    pub counts: PointFilterCounts,
}

/// `(azimuth, elevation)` of a radar-frame position, rad: `atan2(y, x)` and
/// `atan2(z, hypot(x, y))`, the angles the gates of [`PointFilterConfig`] test.
pub fn azimuth_elevation(p: &nalgebra::Vector3<f64>) -> (f64, f64) {
    (p.y.atan2(p.x), p.z.atan2(p.x.hypot(p.y)))
}

/// Classifies one point: `Ok(())` if kept, else the first reason it fails.
pub fn check_point(point: &RadarPoint, config: &PointFilterConfig) -> Result<(), PointRejection> {
    let p = &point.position;
    let intensity_finite = point.intensity.is_none_or(f64::is_finite);
    if !(p.iter().all(|c| c.is_finite()) && point.doppler.is_finite() && intensity_finite) {
        return Err(PointRejection::NonFinite);
    }
    let horizontal = p.x.hypot(p.y);
    let range = horizontal.hypot(p.z);
    // Written as negated "inside" tests so that a NaN limit rejects the point.
    if !(range > 0.0 && range >= config.min_range_m && range <= config.max_range_m) {
        return Err(PointRejection::OutOfRange);
    }
    let azimuth_inside = p.y.atan2(p.x).abs().to_degrees() <= config.max_abs_azimuth_deg;
    if !azimuth_inside {
        return Err(PointRejection::OutsideAzimuth);
    }
    let elevation_inside = p.z.atan2(horizontal).abs().to_degrees() <= config.max_abs_elevation_deg;
    if !elevation_inside {
        return Err(PointRejection::OutsideElevation);
    }
    if let (Some(min), Some(intensity)) = (config.min_intensity, point.intensity) {
        let strong_enough = intensity >= min;
        if !strong_enough {
            return Err(PointRejection::LowIntensity);
        }
    }
    Ok(())
}

/// Filters a scan's points; see [`filter_points_into`] to reuse the output buffer.
pub fn filter_points(points: &[RadarPoint], config: &PointFilterConfig) -> FilteredPoints {
    let (mut kept, mut outside_angles) = (Vec::with_capacity(points.len()), Vec::new());
    let counts = filter(points, config, &mut kept, Some(&mut outside_angles));
    FilteredPoints { points: kept, outside_angles, counts }
}

/// Clears `kept`, fills it with the points that pass every gate (input order) and
/// returns the counts per reason.
pub fn filter_points_into(
    points: &[RadarPoint],
    config: &PointFilterConfig,
    kept: &mut Vec<RadarPoint>,
) -> PointFilterCounts {
    filter(points, config, kept, None)
}

/// [`filter_points_into`], also collecting the points the angle gates alone drop.
fn filter(
    points: &[RadarPoint],
    config: &PointFilterConfig,
    kept: &mut Vec<RadarPoint>,
    mut outside_angles: Option<&mut Vec<RadarPoint>>,
) -> PointFilterCounts {
    kept.clear();
    let mut counts = PointFilterCounts { input: points.len(), ..Default::default() };
    for point in points {
        let rejection = check_point(point, config);
        match rejection {
            Ok(()) => kept.push(*point),
            Err(PointRejection::NonFinite) => counts.non_finite += 1,
            Err(PointRejection::OutOfRange) => counts.out_of_range += 1,
            Err(PointRejection::OutsideAzimuth) => counts.outside_azimuth += 1,
            Err(PointRejection::OutsideElevation) => counts.outside_elevation += 1,
            Err(PointRejection::LowIntensity) => counts.low_intensity += 1,
        }
        let angles_only = matches!(rejection, Err(PointRejection::OutsideAzimuth | PointRejection::OutsideElevation));
        if let (true, Some(outside)) = (angles_only, outside_angles.as_deref_mut()) {
            outside.push(*point);
        }
    }
    counts.kept = kept.len();
    counts
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn point(x: f64, y: f64, z: f64) -> RadarPoint {
        RadarPoint { position: Vector3::new(x, y, z), doppler: 0.1, intensity: None }
    }

    fn spherical(range: f64, azimuth_deg: f64, elevation_deg: f64) -> RadarPoint {
        let (az, el) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        point(range * el.cos() * az.cos(), range * el.cos() * az.sin(), range * el.sin())
    }

    #[test]
    fn the_points_beyond_the_angle_gates_alone_are_kept_aside() {
        let config = PointFilterConfig::default();
        let beyond = [spherical(3.0, 70.0, 0.0), spherical(3.0, 0.0, 30.0)];
        let dropped_otherwise = [spherical(20.0, 70.0, 0.0), point(f64::NAN, 0.0, 0.0)];
        let mut input = vec![spherical(3.0, 10.0, 5.0)];
        input.extend(beyond);
        input.extend(dropped_otherwise);
        let filtered = filter_points(&input, &config);
        assert_eq!(filtered.points, vec![input[0]]);
        assert_eq!(filtered.outside_angles, beyond.to_vec());
        assert_eq!(filter_points(&input[..1], &config).outside_angles, vec![]);
    }

    #[test]
    fn defaults_are_valid_and_keep_a_boresight_point() {
        let config = PointFilterConfig::default();
        assert_eq!(config.validate(), Ok(()));
        assert_eq!(check_point(&point(2.0, 0.0, 0.0), &config), Ok(()));
    }

    #[test]
    fn each_gate_rejects_just_outside_and_keeps_just_inside() {
        let c = PointFilterConfig::default();
        let cases = [
            (spherical(0.29, 0.0, 0.0), Err(PointRejection::OutOfRange)),
            (spherical(0.31, 0.0, 0.0), Ok(())),
            (spherical(10.01, 0.0, 0.0), Err(PointRejection::OutOfRange)),
            (spherical(9.99, 0.0, 0.0), Ok(())),
            (spherical(3.0, 65.5, 0.0), Err(PointRejection::OutsideAzimuth)),
            (spherical(3.0, -65.5, 0.0), Err(PointRejection::OutsideAzimuth)),
            (spherical(3.0, 64.5, 0.0), Ok(())),
            (spherical(3.0, 0.0, 25.5), Err(PointRejection::OutsideElevation)),
            (spherical(3.0, 0.0, -25.5), Err(PointRejection::OutsideElevation)),
            (spherical(3.0, -64.0, -24.5), Ok(())),
            (point(-3.0, 0.0, 0.0), Err(PointRejection::OutsideAzimuth)),
        ];
        for (p, expected) in cases {
            assert_eq!(check_point(&p, &c), expected, "{:?}", p.position);
        }
    }

    #[test]
    fn non_finite_values_are_dropped_first() {
        let c = PointFilterConfig::default();
        let mut bad = [point(f64::NAN, 0.0, 0.0), point(1.0, f64::INFINITY, 0.0), point(2.0, 0.0, 0.0)];
        bad[2].doppler = f64::NAN;
        for p in bad {
            assert_eq!(check_point(&p, &c), Err(PointRejection::NonFinite));
        }
        let mut nan_intensity = point(2.0, 0.0, 0.0);
        nan_intensity.intensity = Some(f64::NAN);
        assert_eq!(check_point(&nan_intensity, &c), Err(PointRejection::NonFinite));
    }

    #[test]
    fn origin_is_rejected_even_with_zero_min_range() {
        let c = PointFilterConfig { min_range_m: 0.0, ..Default::default() };
        assert_eq!(check_point(&point(0.0, 0.0, 0.0), &c), Err(PointRejection::OutOfRange));
    }

    #[test]
    fn intensity_gate_applies_only_to_points_with_intensity() {
        let c = PointFilterConfig { min_intensity: Some(5.0), ..Default::default() };
        let mut weak = point(2.0, 0.0, 0.0);
        weak.intensity = Some(4.9);
        let mut strong = weak;
        strong.intensity = Some(5.0);
        let unknown = point(2.0, 0.0, 0.0);
        assert_eq!(check_point(&weak, &c), Err(PointRejection::LowIntensity));
        assert_eq!(check_point(&strong, &c), Ok(()));
        assert_eq!(check_point(&unknown, &c), Ok(()));
    }

    #[test]
    fn counts_add_up_and_order_is_kept() {
        let c = PointFilterConfig { min_intensity: Some(1.0), ..Default::default() };
        let mut low = spherical(2.0, 10.0, 0.0);
        low.intensity = Some(0.0);
        let points = vec![
            spherical(2.0, 10.0, 5.0),
            point(f64::NAN, 0.0, 0.0),
            spherical(20.0, 0.0, 0.0),
            spherical(2.0, 80.0, 0.0),
            spherical(2.0, 0.0, 40.0),
            low,
            spherical(5.0, -30.0, -5.0),
        ];
        let out = filter_points(&points, &c);
        assert_eq!(out.points, vec![points[0], points[6]]);
        let expected = PointFilterCounts {
            input: 7,
            kept: 2,
            non_finite: 1,
            out_of_range: 1,
            outside_azimuth: 1,
            outside_elevation: 1,
            low_intensity: 1,
        };
        assert_eq!(out.counts, expected);
        assert_eq!(filter_points(&[], &c), FilteredPoints::default());
    }

    #[test]
    fn invalid_configs_are_reported_and_nan_limits_reject_everything() {
        let bad = [
            PointFilterConfig { min_range_m: 5.0, max_range_m: 1.0, ..Default::default() },
            PointFilterConfig { min_range_m: f64::NAN, ..Default::default() },
            PointFilterConfig { max_abs_azimuth_deg: -1.0, ..Default::default() },
            PointFilterConfig { max_abs_elevation_deg: f64::NAN, ..Default::default() },
            PointFilterConfig { min_intensity: Some(f64::NAN), ..Default::default() },
        ];
        for c in &bad {
            assert!(c.validate().is_err(), "{c:?}");
        }
        let p = point(2.0, 0.0, 0.0);
        assert!(check_point(&p, &bad[1]).is_err());
        assert!(check_point(&p, &bad[3]).is_err());
        let mut with_intensity = p;
        with_intensity.intensity = Some(10.0);
        assert!(check_point(&with_intensity, &bad[4]).is_err());
    }
}
