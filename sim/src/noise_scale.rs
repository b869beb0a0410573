//! Sensor noise times a factor: the simulator side of `rio montecarlo --noise-scale`, which
//! asks how the estimator on its defaults copes with sensors noisier or quieter than the
//! simulator's (docs/montecarlo.md).

use super::SimConfig;

/// Largest accepted scale: beyond it the radar's angle sigmas alone exceed its field of view.
pub const MAX_NOISE_SCALE: f64 = 100.0;

/// A scale that is not a finite number in (0, [`MAX_NOISE_SCALE`]].
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
#[error("noise scale {0} is not in (0, {max}]", max = MAX_NOISE_SCALE)]
pub struct BadNoiseScale(pub f64);

/// Checks a scale.
pub fn check_noise_scale(scale: f64) -> Result<f64, BadNoiseScale> {
    if scale.is_finite() && scale > 0.0 && scale <= MAX_NOISE_SCALE {
        Ok(scale)
    } else {
        Err(BadNoiseScale(scale))
    }
}

/// `sim` with the IMU's white-noise densities and bias random walks and the radar's range,
/// azimuth, elevation and Doppler sigmas times `scale`. The initial biases, the intensity
/// noise, clutter and detection stay as they are: they are not what an estimator's noise
/// settings describe.
pub fn scale_sensor_noise(sim: &SimConfig, scale: f64) -> Result<SimConfig, BadNoiseScale> {
    let s = check_noise_scale(scale)?;
    let mut out = sim.clone();
    let imu = &mut out.imu.noise;
    imu.accel_noise_density *= s;
    imu.gyro_noise_density *= s;
    imu.accel_bias_random_walk *= s;
    imu.gyro_bias_random_walk *= s;
    let radar = &mut out.radar;
    radar.range_sigma_m *= s;
    radar.azimuth_sigma_deg *= s;
    radar.elevation_sigma_deg *= s;
    radar.doppler_sigma_m_s *= s;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_sensor_sigmas_are_scaled_and_nothing_else() {
        let sim = SimConfig::default();
        let s = scale_sensor_noise(&sim, 3.0).unwrap();
        let (a, b) = (&sim.imu.noise, &s.imu.noise);
        assert_eq!(b.accel_noise_density, 3.0 * a.accel_noise_density);
        assert_eq!(b.gyro_noise_density, 3.0 * a.gyro_noise_density);
        assert_eq!(b.accel_bias_random_walk, 3.0 * a.accel_bias_random_walk);
        assert_eq!(b.gyro_bias_random_walk, 3.0 * a.gyro_bias_random_walk);
        assert_eq!(s.radar.range_sigma_m, 3.0 * sim.radar.range_sigma_m);
        assert_eq!(s.radar.azimuth_sigma_deg, 3.0 * sim.radar.azimuth_sigma_deg);
        assert_eq!(s.radar.elevation_sigma_deg, 3.0 * sim.radar.elevation_sigma_deg);
        assert_eq!(s.radar.doppler_sigma_m_s, 3.0 * sim.radar.doppler_sigma_m_s);
        // Put the scaled fields back: everything else is untouched.
        let mut back = s.clone();
        back.imu.noise = sim.imu.noise;
        back.radar.range_sigma_m = sim.radar.range_sigma_m;
        back.radar.azimuth_sigma_deg = sim.radar.azimuth_sigma_deg;
        back.radar.elevation_sigma_deg = sim.radar.elevation_sigma_deg;
        back.radar.doppler_sigma_m_s = sim.radar.doppler_sigma_m_s;
        assert_eq!(back, sim);
        assert_eq!(scale_sensor_noise(&sim, 1.0).unwrap(), sim);
    }

    #[test]
    fn bad_scales_are_errors() {
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY, 101.0] {
            assert!(scale_sensor_noise(&SimConfig::default(), bad).is_err(), "{bad}");
        }
    }
}
