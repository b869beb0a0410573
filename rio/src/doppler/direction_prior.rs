//! Where a radar's static points really are, given where it measured them: the density
//! of the measured azimuths and elevations, learnt over the recent scans, turned into
//! each detection's expected true direction by Tweedie's formula (docs/rio-models.md,
//! "Direction-calibrated Doppler update").
//!
//! For an angle measured as `ã = a + n`, `n ~ N(0, σ²)`, and any distribution of the true
//! `a`, the posterior mean and variance follow from the density `p` of the *measured*
//! angles alone (Efron 2011, "Tweedie's formula and selection bias"):
//!
//! ```text
//! E[a | ã] = ã + σ² (log p)'(ã),    Var[a | ã] = σ² (1 + σ² (log p)''(ã))
//! ```
//!
//! Inside a field of view whose measured density is flat, a detection is where it was
//! measured; near the edge the density falls and the formula moves it inwards, by as much
//! as the edge says. The density is learnt from every detection in range, beyond the
//! preprocessing's angle gate too: conditioned on its measured angle a point's posterior
//! does not depend on the gate, so a gate narrower than the field of view (which keeps
//! only the inward-noisy detections near it) is no edge.

use crate::models::SphericalSigmas;
use crate::preprocess::azimuth_elevation;
use nalgebra::Vector3;
use sensors::RadarPoint;

/// Width of a histogram bin, rad (0.25°).
const BIN: f64 = 0.25 * std::f64::consts::PI / 180.0;
/// Memory of the density, in points: each new point weighs `1/MEMORY` of the total.
const MEMORY: f64 = 5000.0;
/// Points seen before the density is used (before: a flat prior, no shift).
const MIN_POINTS: f64 = 300.0;
/// Kernel bandwidth as a share of the angle's σ: narrow enough not to flatten the edge
/// (the smoothing adds `(SMOOTHING σ)²` to the measured spread: at half of σ the mission's
/// scans at twice the default noise came out 1.8 % short along the velocity, at a quarter
/// 0.5 %), wide enough to smooth the histogram.
const SMOOTHING: f64 = 0.25;
/// The log density is floored at this share of its peak: beyond the field of view, where
/// nothing is measured, the shift is bounded by [`MAX_SHIFT_SIGMAS`] instead of infinite.
const DENSITY_FLOOR: f64 = 1e-3;
/// Scans between recomputations of the densities' derivatives (the density has a memory
/// of tens of scans; a new σ recomputes at once).
const REFRESH_SCANS: u32 = 4;
/// Relative change of an angular σ that recomputes the derivatives before their time.
const REFRESH_SIGMA_CHANGE: f64 = 0.05;
/// A bin counts as occupied above this share of the fullest bin (for the quantisation step).
const QUANTISED_FLOOR: f64 = 1e-3;
/// Occupied bins further apart than this on average are a radar's quantised angles.
const QUANTISED_SPACING_BINS: f64 = 2.0;
/// Largest posterior shift, in σ (a Gaussian error rarely exceeds it).
const MAX_SHIFT_SIGMAS: f64 = 2.0;
/// Bounds of the posterior variance, as shares of `σ²`: a log-concave prior only narrows
/// it, a two-peaked one can widen it; an estimated density's curvature is noisy at both
/// ends.
const VARIANCE_SHARE: (f64, f64) = (0.05, 2.0);

/// The density of one measured angle over `[−limit, limit]`.
#[derive(Clone, Debug)]
struct AngleDensity {
    limit: f64,
    counts: Vec<f64>,
    /// `(log p)'` and `(log p)''` at the bin centres, from the last refresh (zero: flat).
    slope: Vec<f64>,
    curvature: Vec<f64>,
}

impl AngleDensity {
    fn new(limit_rad: f64) -> Self {
        let bins = ((2.0 * limit_rad / BIN).ceil() as usize).max(1);
        AngleDensity { limit: limit_rad, counts: vec![0.0; bins], slope: vec![0.0; bins], curvature: vec![0.0; bins] }
    }

    fn bin_position(&self, angle: f64) -> f64 {
        (angle + self.limit) / BIN - 0.5
    }

    fn add(&mut self, angle: f64) {
        let i = self.bin_position(angle).round();
        if angle.is_finite() && i >= 0.0 && (i as usize) < self.counts.len() {
            self.counts[i as usize] += 1.0;
        }
    }

    /// The spacing of the measured values where a radar reports quantised angles (the TI
    /// mmWave demo's angle bins: 63 distinct elevations in 17 872 detections of the TI
    /// recording), rad; 0 where the occupied bins leave no gaps (continuous angles). The
    /// occupied bins are those above `QUANTISED_FLOOR` of the fullest.
    fn quantisation_step(&self) -> f64 {
        let peak = self.counts.iter().cloned().fold(0.0, f64::max);
        let occupied: Vec<usize> =
            (0..self.counts.len()).filter(|&i| self.counts[i] > QUANTISED_FLOOR * peak).collect();
        let (Some(first), Some(last)) = (occupied.first(), occupied.last()) else { return 0.0 };
        if occupied.len() < 2 {
            return 0.0;
        }
        let spacing = (last - first) as f64 / (occupied.len() - 1) as f64;
        if spacing > QUANTISED_SPACING_BINS {
            spacing * BIN
        } else {
            0.0
        }
    }

    /// Recomputes the log-density derivatives with a Gaussian kernel of `bandwidth` rad, or
    /// of the quantisation step where that is wider (a comb of measured values would
    /// otherwise read as a density with a peak at every value), renormalised by the
    /// kernel's mass inside the histogram at its ends.
    fn refresh(&mut self, bandwidth: f64) {
        let bandwidth = bandwidth.max(self.quantisation_step());
        let n = self.counts.len();
        let h = (bandwidth / BIN).max(1.0);
        let reach = (3.0 * h).ceil() as isize;
        let kernel: Vec<f64> = (-reach..=reach).map(|k| (-0.5 * (k as f64 / h).powi(2)).exp()).collect();
        let density: Vec<f64> = (0..n as isize)
            .map(|i| {
                let (mut mass, mut norm) = (0.0, 0.0);
                for (k, w) in (-reach..=reach).zip(&kernel) {
                    if let Some(c) = usize::try_from(i + k).ok().and_then(|j| self.counts.get(j)) {
                        mass += w * c;
                        norm += w;
                    }
                }
                mass / norm
            })
            .collect();
        let floor = DENSITY_FLOOR * density.iter().cloned().fold(0.0, f64::max) + f64::MIN_POSITIVE;
        let log: Vec<f64> = density.iter().map(|d| (d + floor).ln()).collect();
        self.slope = gradient(&log);
        self.curvature = gradient(&self.slope);
    }

    /// `((log p)', (log p)'')` at `angle`, linearly interpolated.
    fn derivatives(&self, angle: f64) -> (f64, f64) {
        let x = self.bin_position(angle).clamp(0.0, (self.counts.len() - 1) as f64);
        let (i, f) = (x.floor() as usize, x.fract());
        let j = (i + 1).min(self.counts.len() - 1);
        let lerp = |v: &[f64]| v[i] + f * (v[j] - v[i]);
        (lerp(&self.slope), lerp(&self.curvature))
    }

    /// The posterior mean and variance of the true angle measured as `angle` with noise σ.
    fn posterior(&self, angle: f64, sigma: f64) -> (f64, f64) {
        let var = sigma * sigma;
        let (slope, curvature) = self.derivatives(angle);
        let shift = (var * slope).clamp(-MAX_SHIFT_SIGMAS * sigma, MAX_SHIFT_SIGMAS * sigma);
        let share = (1.0 + var * curvature).clamp(VARIANCE_SHARE.0, VARIANCE_SHARE.1);
        (angle + shift, var * share)
    }
}

/// Central differences per bin (one-sided at the ends), per radian.
fn gradient(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            if b > a {
                (v[b] - v[a]) / ((b - a) as f64 * BIN)
            } else {
                0.0
            }
        })
        .collect()
}

/// The learnt density of a radar's measured azimuths and elevations (taken as
/// independent), in front of the radar.
#[derive(Clone, Debug)]
pub struct DirectionPrior {
    azimuth: AngleDensity,
    elevation: AngleDensity,
    /// Points in the histograms (forgotten ones weigh less).
    weight: f64,
    /// The σ of the last recomputation, and the scans observed since.
    refreshed_at: Option<SphericalSigmas>,
    scans_since_refresh: u32,
}

impl Default for DirectionPrior {
    fn default() -> Self {
        Self::new()
    }
}

impl DirectionPrior {
    /// An empty prior over the directions in front of the radar (|azimuth| and |elevation|
    /// up to 90°).
    pub fn new() -> Self {
        DirectionPrior {
            azimuth: AngleDensity::new(std::f64::consts::FRAC_PI_2),
            elevation: AngleDensity::new(std::f64::consts::FRAC_PI_2),
            weight: 0.0,
            refreshed_at: None,
            scans_since_refresh: 0,
        }
    }

    /// Adds one scan's detections (radar frame), forgetting the oldest share: every
    /// detection in range, `inside` the angle gate and `beyond` it, so that the gate is no
    /// edge.
    pub fn observe(&mut self, inside: &[RadarPoint], beyond: &[RadarPoint]) {
        let keep = (-((inside.len() + beyond.len()) as f64) / MEMORY).exp();
        for density in [&mut self.azimuth, &mut self.elevation] {
            density.counts.iter_mut().for_each(|c| *c *= keep);
        }
        self.weight *= keep;
        self.scans_since_refresh += 1;
        for p in inside.iter().chain(beyond) {
            let (azimuth, elevation) = azimuth_elevation(&p.position);
            self.azimuth.add(azimuth);
            self.elevation.add(elevation);
            self.weight += 1.0;
        }
    }

    /// Recomputes the densities' derivatives for the angular noise `sigmas` (before the
    /// scan's [`DirectionPrior::estimate`]s) when they are due: every `REFRESH_SCANS`
    /// observations, or at once for a σ changed by `REFRESH_SIGMA_CHANGE`. Flat until
    /// `MIN_POINTS` were seen.
    pub fn refresh(&mut self, sigmas: &SphericalSigmas) {
        let changed = |a: f64, b: f64| (a - b).abs() > REFRESH_SIGMA_CHANGE * b.abs().max(f64::MIN_POSITIVE);
        let due = match &self.refreshed_at {
            None => true,
            Some(last) => {
                self.scans_since_refresh >= REFRESH_SCANS
                    || changed(sigmas.azimuth, last.azimuth)
                    || changed(sigmas.elevation, last.elevation)
            }
        };
        if self.weight < MIN_POINTS || !due {
            return;
        }
        self.azimuth.refresh(SMOOTHING * sigmas.azimuth);
        self.elevation.refresh(SMOOTHING * sigmas.elevation);
        self.refreshed_at = Some(*sigmas);
        self.scans_since_refresh = 0;
    }

    /// `E[u | ũ]`, the expected true direction of a detection at `position` (radar frame)
    /// whose angles have the noise `sigmas`: shorter than a unit vector by the angles'
    /// remaining spread. None for a point at the origin or not finite.
    pub fn estimate(&self, position: &Vector3<f64>, sigmas: &SphericalSigmas) -> Option<Vector3<f64>> {
        if !(position.iter().all(|c| c.is_finite()) && position.norm() > 0.0) {
            return None;
        }
        let (azimuth, elevation) = azimuth_elevation(position);
        let (a, var_a) = self.azimuth.posterior(azimuth, sigmas.azimuth);
        let (e, var_e) = self.elevation.posterior(elevation, sigmas.elevation);
        // E[cos x] = cos m e^(−s²/2), E[sin x] = sin m e^(−s²/2) for x ~ N(m, s²).
        let (ka, ke) = ((-0.5 * var_a).exp(), (-0.5 * var_e).exp());
        let (cos_e, sin_e) = (e.cos() * ke, e.sin() * ke);
        Some(Vector3::new(cos_e * a.cos() * ka, cos_e * a.sin() * ka, sin_e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(azimuth_deg: f64, elevation_deg: f64) -> RadarPoint {
        let (a, e) = (azimuth_deg.to_radians(), elevation_deg.to_radians());
        RadarPoint {
            position: Vector3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin()) * 3.0,
            doppler: 0.0,
            intensity: None,
        }
    }

    fn sigmas(az_deg: f64, el_deg: f64) -> SphericalSigmas {
        SphericalSigmas { range: 0.05, azimuth: az_deg.to_radians(), elevation: el_deg.to_radians() }
    }

    /// Measured elevations of a uniform ±`half_fov_deg` field of view with 3° noise, from
    /// a fixed quasi-random sequence (no RNG dependency in a unit test).
    fn box_prior(half_fov_deg: f64) -> DirectionPrior {
        let mut prior = DirectionPrior::new();
        let pts: Vec<_> = (0..20000)
            .map(|i| {
                let u = (i as f64 * 0.618_033_988_75).fract();
                let w = (i as f64 * 0.754_877_666_2).fract().max(1e-12);
                let phase = 2.0 * std::f64::consts::PI * (i as f64 * 0.569_840_290_99).fract();
                let z = (-2.0 * w.ln()).sqrt() * phase.cos();
                point(0.0, half_fov_deg * (2.0 * u - 1.0) + 3.0 * z)
            })
            .collect();
        prior.observe(&pts, &[]);
        prior.refresh(&sigmas(1.5, 3.0));
        prior
    }

    fn estimated_elevation_deg(prior: &DirectionPrior, elevation_deg: f64) -> f64 {
        let d = prior.estimate(&point(0.0, elevation_deg).position, &sigmas(1.5, 3.0)).unwrap();
        d.z.atan2(d.x.hypot(d.y)).to_degrees()
    }

    #[test]
    fn interior_points_stay_and_edge_points_move_inwards() {
        let prior = box_prior(15.0);
        assert!(estimated_elevation_deg(&prior, 0.0).abs() < 0.3);
        assert!((estimated_elevation_deg(&prior, 5.0) - 5.0).abs() < 0.5);
        // Measured 20°, 5° beyond a 15° edge: the exact posterior mean of a uniform field
        // of view is that of N(20°, 3²) cut at 15°, 13.8° (the shift is bounded at 2σ).
        for measured in [20.0, -20.0] {
            let e = estimated_elevation_deg(&prior, measured).abs();
            assert!((13.5..15.5).contains(&e), "{measured}: {e}");
        }
    }

    #[test]
    fn points_well_inside_a_wide_field_of_view_stay() {
        // ±30°: a point measured at 24° (where a ±25° gate would cut) is 2σ from the edge.
        let prior = box_prior(30.0);
        let e = estimated_elevation_deg(&prior, 24.0);
        assert!((e - 24.0).abs() < 0.6, "{e}");
    }

    #[test]
    fn quantised_angles_are_smoothed_over_their_step() {
        // Elevations uniform over ±30°, reported on a 1.8° grid (a radar's angle bins).
        let mut prior = DirectionPrior::new();
        let pts: Vec<_> = (0..20000)
            .map(|i| {
                let e = 60.0 * (i as f64 * 0.618_033_988_75).fract() - 30.0;
                point(0.0, (e / 1.8).round() * 1.8)
            })
            .collect();
        prior.observe(&pts, &[]);
        prior.refresh(&sigmas(1.5, 3.0));
        let step = prior.elevation.quantisation_step().to_degrees();
        assert!((1.7..1.9).contains(&step), "{step}");
        assert_eq!(prior.azimuth.quantisation_step(), 0.0, "a single value is no grid");
        // Inside the flat field of view a detection keeps its angle and its full variance:
        // a kernel narrower than the step reads a peak at every grid value.
        let (mean, variance) = prior.elevation.posterior(10.8f64.to_radians(), 3f64.to_radians());
        assert!((mean.to_degrees() - 10.8).abs() < 0.3, "{}", mean.to_degrees());
        let share = variance / 3f64.to_radians().powi(2);
        assert!((0.7..1.3).contains(&share), "{share}");
        assert_eq!(box_prior(15.0).elevation.quantisation_step(), 0.0, "continuous angles");
    }

    #[test]
    fn empty_and_exact_priors_do_not_move_points() {
        // Flat: only the second-order shortening of the mean, which tilts it by hundredths.
        let prior = DirectionPrior::new();
        assert!((estimated_elevation_deg(&prior, 20.0) - 20.0).abs() < 0.05);
        let exact = box_prior(15.0);
        let d = exact.estimate(&point(10.0, 20.0).position, &sigmas(0.0, 0.0)).unwrap();
        assert!((d - point(10.0, 20.0).position / 3.0).norm() < 1e-12);
        assert!(exact.estimate(&Vector3::zeros(), &sigmas(1.0, 1.0)).is_none());
    }
}
