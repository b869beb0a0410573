//! The radar's field of view as its static scene shows it. The preprocessing's angle gates
//! are a field of view plus a margin for the angular noise; the defaults are the TI
//! AWR1843's. A radar that sees wider has its static scene beyond them, and a gate inside
//! the field of view keeps, near it, only the detections whose angular noise points
//! inwards: a one-sided truncation that biases the Doppler velocity (docs/rio.md,
//! "A radar wider than the gate"). Where more than [`WIDER_SHARE`] of the static
//! detections lie beyond a configured gate, the gate moves out to the static scene's
//! extent plus the margin the configured gate has over the AWR1843's field of view.

use crate::preprocess::{azimuth_elevation, PointFilterConfig};
use sensors::RadarPoint;

/// Width of a bin of the |angle| histograms, degrees.
const BIN_DEG: f64 = 0.5;
/// Memory of the histograms, in points: each new point weighs `1/MEMORY` of the total.
const MEMORY: f64 = 5000.0;
/// Static detections seen before a gate may move.
const MIN_POINTS: f64 = 300.0;
/// Share of the static detections beyond a configured gate that shows a wider field of
/// view. A radar inside the gate leaves only its noise tails beyond it (the simulated
/// AWR1843 at three times its angular noise: 3 % beyond ±25° of elevation); a wider one
/// its scene (shared/data flight-b's ±30° radar: 24 %).
pub const WIDER_SHARE: f64 = 0.05;
/// The static scene's extent: the |angle| within which this share of its detections lie.
const EXTENT_QUANTILE: f64 = 0.995;
/// The margin of a moved gate beyond the extent, in configured angular σ (the defaults'
/// gates are the AWR1843's field of view plus three).
const MARGIN_SIGMAS: f64 = 3.0;

/// The angle gates of one scan, degrees of |azimuth| and |elevation|.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AngleGates {
    pub azimuth_deg: f64,
    pub elevation_deg: f64,
}

impl AngleGates {
    /// Whether a point's measured direction (radar frame) lies within both gates.
    pub fn admit(&self, point: &RadarPoint) -> bool {
        let (azimuth, elevation) = azimuth_elevation(&point.position);
        azimuth.abs().to_degrees() <= self.azimuth_deg && elevation.abs().to_degrees() <= self.elevation_deg
    }
}

/// The histogram of one |angle| of the static detections, and the gate it implies.
#[derive(Clone, Debug)]
struct Extent {
    configured_deg: f64,
    margin_deg: f64,
    counts: Vec<f64>,
}

impl Extent {
    fn new(configured_deg: f64, sigma_deg: f64) -> Self {
        let bins = (90.0 / BIN_DEG).ceil() as usize + 1;
        Extent { configured_deg, margin_deg: MARGIN_SIGMAS * sigma_deg, counts: vec![0.0; bins] }
    }

    fn add(&mut self, angle_deg: f64) {
        let i = (angle_deg.abs() / BIN_DEG).floor();
        if i.is_finite() && (i as usize) < self.counts.len() {
            self.counts[i as usize] += 1.0;
        }
    }

    /// The configured gate, or the static scene's extent plus the margin where more than
    /// [`WIDER_SHARE`] of it lies beyond the configured gate.
    fn gate_deg(&self) -> f64 {
        let total: f64 = self.counts.iter().sum();
        let first_beyond = (self.configured_deg / BIN_DEG).ceil() as usize;
        let beyond: f64 = self.counts.iter().skip(first_beyond).sum();
        if total < MIN_POINTS || beyond <= WIDER_SHARE * total {
            return self.configured_deg;
        }
        let mut within = 0.0;
        let extent_bins = self.counts.iter().position(|c| {
            within += c;
            within >= EXTENT_QUANTILE * total
        });
        let extent = (extent_bins.unwrap_or(self.counts.len()) + 1) as f64 * BIN_DEG;
        (extent + self.margin_deg).clamp(self.configured_deg, 90.0)
    }
}

/// What the static scenes so far say of the radar's field of view.
#[derive(Clone, Debug)]
pub struct FieldOfView {
    azimuth: Extent,
    elevation: Extent,
}

impl FieldOfView {
    /// Starts at the configured gates, with the configured angular σ (degrees) for the
    /// margin of a moved one.
    pub fn new(config: &PointFilterConfig, azimuth_sigma_deg: f64, elevation_sigma_deg: f64) -> Self {
        FieldOfView {
            azimuth: Extent::new(config.max_abs_azimuth_deg, azimuth_sigma_deg),
            elevation: Extent::new(config.max_abs_elevation_deg, elevation_sigma_deg),
        }
    }

    /// Adds one scan's static detections, within the gates and beyond them, forgetting
    /// the oldest share.
    pub fn observe(&mut self, within: &[RadarPoint], beyond: &[RadarPoint]) {
        let keep = (-((within.len() + beyond.len()) as f64) / MEMORY).exp();
        for extent in [&mut self.azimuth, &mut self.elevation] {
            extent.counts.iter_mut().for_each(|c| *c *= keep);
        }
        for (azimuth, elevation) in within.iter().chain(beyond).map(|p| azimuth_elevation(&p.position)) {
            self.azimuth.add(azimuth.to_degrees());
            self.elevation.add(elevation.to_degrees());
        }
    }

    /// The gates for the next scan.
    pub fn gates(&self) -> AngleGates {
        AngleGates { azimuth_deg: self.azimuth.gate_deg(), elevation_deg: self.elevation.gate_deg() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn point(azimuth_deg: f64, elevation_deg: f64) -> RadarPoint {
        let (a, e) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        RadarPoint {
            position: Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin()) * 4.0,
            doppler: 0.0,
            intensity: None,
        }
    }

    /// Static detections spread evenly over ±`half_deg` of elevation (azimuth ±40°).
    fn scene(half_deg: f64, n: usize) -> Vec<RadarPoint> {
        (0..n)
            .map(|i| {
                let u = (i as f64 * 0.618_033_988_75).fract();
                let w = (i as f64 * 0.754_877_666_2).fract();
                point(80.0 * w - 40.0, half_deg * (2.0 * u - 1.0))
            })
            .collect()
    }

    fn learnt(half_deg: f64) -> AngleGates {
        let mut fov = FieldOfView::new(&PointFilterConfig::default(), 1.5, 3.0);
        let points = scene(half_deg, 4000);
        let (within, beyond): (Vec<_>, Vec<_>) = points.into_iter().partition(|p| fov.gates().admit(p));
        fov.observe(&within, &beyond);
        fov.gates()
    }

    #[test]
    fn a_radar_inside_the_gates_keeps_them() {
        let gates = learnt(15.0);
        assert_eq!(gates, AngleGates { azimuth_deg: 65.0, elevation_deg: 25.0 });
        // ±26°: 4 % of the scene beyond ±25°, its noise tails as far as the gate can tell.
        assert_eq!(learnt(26.0).elevation_deg, 25.0);
    }

    #[test]
    fn a_wider_radar_moves_the_gate_to_its_scene_plus_the_margin() {
        // ±30°: a sixth beyond ±25°. The extent (99.5 %) is 30°, the margin 3 × 3°.
        let gates = learnt(30.0);
        assert!((gates.elevation_deg - 39.0).abs() <= 0.6, "{gates:?}");
        assert_eq!(gates.azimuth_deg, 65.0);
        assert!(gates.admit(&point(0.0, 38.0)) && !gates.admit(&point(0.0, 40.0)));
    }

    #[test]
    fn too_few_points_keep_the_configured_gates() {
        let mut fov = FieldOfView::new(&PointFilterConfig::default(), 1.5, 3.0);
        fov.observe(&[], &scene(60.0, 200));
        assert_eq!(fov.gates().elevation_deg, 25.0);
    }
}
