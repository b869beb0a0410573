//! What the radar stages of one scan share: its points, the static points the Doppler
//! stage found, the detections a matching stage has claimed, and the trails ready to
//! become landmarks.

use crate::trails::Trail;
use eskf::Time;
use sensors::RadarPoint;

/// One scan as the radar stages pass it along.
#[derive(Clone, Debug, Default)]
pub struct ScanData {
    /// The scan's measurement time on the IMU clock.
    pub t: Time,
    /// The preprocessed points (Doppler-unwrapped once the Doppler stage ran).
    pub points: Vec<RadarPoint>,
    /// The points the preprocessing's angle gate alone dropped (preprocess::FilteredPoints).
    pub outside_angles: Vec<RadarPoint>,
    /// The points the Doppler stage found static (None: it found no ego-velocity).
    pub static_points: Option<Vec<RadarPoint>>,
    /// The Doppler noise σ the radar's static points show, as the Doppler stage has
    /// learnt it (not floored at the configured σ), m/s; None before it ran.
    pub learnt_doppler_sigma: Option<f64>,
    /// Per detection ([`ScanData::detections`]): claimed by a matching stage already.
    pub taken: Vec<bool>,
    /// Sequence number of the current scan's clone.
    pub clone_seq: u64,
    /// Trails ready to become landmarks (the trail stage offers them, the landmark stage
    /// takes them; what is left goes back to the trails).
    pub promotable: Vec<Trail>,
}

impl ScanData {
    /// The detections matching stages work on: the static points when the Doppler stage
    /// found them, else every point.
    pub fn detections(&self) -> &[RadarPoint] {
        self.static_points.as_deref().unwrap_or(&self.points)
    }

    /// Sets the static points and resets the claims.
    pub fn set_static_points(&mut self, points: Option<Vec<RadarPoint>>) {
        self.static_points = points;
        self.taken = vec![false; self.detections().len()];
    }

    pub fn is_taken(&self, detection: usize) -> bool {
        self.taken.get(detection).copied().unwrap_or(false)
    }
}
