//! The estimator configuration that matches the simulated sensors.
//!
//! A consistency test (docs/montecarlo.md) asks whether the filter's covariance matches
//! its errors when its noise model is right; on real data nobody knows the noise that well,
//! and the estimator's defaults (RioConfig) are those of a real drone, with propeller
//! vibration in the IMU noise. On simulated data the noise is known exactly, so
//! `--matched-noise` of `rio run`, `rio montecarlo` and `rio fly` tells the estimator what
//! the simulator used: a consistency reference, not an acceptance figure
//! (batch/src/estimator_noise.rs).

use rio::RioConfig;
use rio_sim::SimConfig;

/// `base` with the simulated sensors' noise: the IMU's densities and bias random walks,
/// the radar's range, angle and Doppler sigmas, and its Doppler aliasing limit. A
/// noise-free sensor keeps `base`'s values (a filter with no process or measurement noise
/// at all would be singular), as do the settings the simulator has no counterpart for.
pub fn matched_estimator_config(sim: &SimConfig, base: RioConfig) -> RioConfig {
    let mut config = base;
    if !(sim.noise_free || sim.imu.noise_free) {
        config.imu = sim.imu.noise;
    }
    if !(sim.noise_free || sim.radar.noise_free) {
        let radar = &sim.radar;
        config.radar.range_sigma_m = radar.range_sigma_m;
        config.radar.azimuth_sigma_deg = radar.azimuth_sigma_deg;
        config.radar.elevation_sigma_deg = radar.elevation_sigma_deg;
        config.radar.doppler_sigma_m_s = radar.doppler_sigma_m_s;
    }
    config.doppler_unwrap.unambiguous_velocity_m_s = Some(sim.radar.max_unambiguous_velocity_m_s);
    config
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noisy_sensors_are_copied_and_noise_free_ones_keep_the_base() {
        let sim = SimConfig::default();
        let c = matched_estimator_config(&sim, RioConfig::default());
        assert_eq!(c.imu, sim.imu.noise);
        assert_eq!(c.radar.doppler_sigma_m_s, sim.radar.doppler_sigma_m_s);
        assert_eq!(c.radar.elevation_sigma_deg, sim.radar.elevation_sigma_deg);
        assert_eq!(c.doppler_unwrap.unambiguous_velocity_m_s, Some(sim.radar.max_unambiguous_velocity_m_s));
        let quiet = SimConfig { noise_free: true, ..SimConfig::default() };
        let c = matched_estimator_config(&quiet, RioConfig::default());
        assert_eq!(c.imu, RioConfig::default().imu);
        assert_eq!(c.radar, RioConfig::default().radar);
    }
}
