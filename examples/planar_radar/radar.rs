//! The simulated planar radar: the project's simulator with an automotive-style
//! radar (a thin vertical beam, no Doppler aliasing at drone speeds), and the
//! projection of every detection into the radar's plane, as such a radar reports it.

use nalgebra::Vector3;
use rio::preprocess::PointFilterConfig;
use rio_sim::SimConfig;
use sensors::{RadarPoint, RadarScan};

/// Half the vertical beam, deg: points come from elevations in ±this.
pub const BEAM_HALF_ELEVATION_DEG: f64 = 5.0;
/// Doppler noise of the radar itself (1 σ), m/s.
pub const DOPPLER_SIGMA: f64 = 0.04;

/// The default mission, seen by the planar radar.
pub fn sim_config(seed: u64) -> SimConfig {
    let mut cfg = SimConfig { seed, ..SimConfig::default() };
    let radar = &mut cfg.radar;
    radar.rate_hz = 20.0; // an automotive radar's rate; the estimator takes scans at any time
    radar.fov_elevation_deg = 2.0 * BEAM_HALF_ELEVATION_DEG;
    radar.doppler_sigma_m_s = DOPPLER_SIGMA;
    // Automotive chirps: no Doppler aliasing at drone speeds.
    radar.max_unambiguous_velocity_m_s = 20.0;
    // Mounting: the paper's (in front of the IMU, pitched 45° down). A level radar
    // would never see the vertical velocity (main.rs explains).
    cfg
}

/// The field of view the filter accepts. Elevation is always 0 after the projection,
/// so only range and azimuth gate anything.
pub fn point_filter() -> PointFilterConfig {
    PointFilterConfig { min_range_m: 0.3, max_range_m: 10.0, max_abs_azimuth_deg: 60.0, ..PointFilterConfig::default() }
}

/// The scan as a range-azimuth radar reports it: `ρ [cos a, sin a, 0]` (range and
/// azimuth kept, elevation lost).
pub fn project_to_plane(scan: &RadarScan) -> RadarScan {
    let points = scan
        .points
        .iter()
        .map(|p| {
            let azimuth = p.position.y.atan2(p.position.x);
            let position = Vector3::new(azimuth.cos(), azimuth.sin(), 0.0) * p.position.norm();
            RadarPoint { position, ..*p }
        })
        .collect();
    RadarScan { t: scan.t, points }
}
