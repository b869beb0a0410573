//! What a configuration must hold before an estimator is built from it: probabilities in
//! `(0, 1]`, noise levels positive and finite, counts that leave the filter something to
//! do. A value outside them would not fail loudly later: a gate probability of 99 (a
//! percentage) opens the gate, a σ of 0 makes an update infinitely certain.

use super::RioConfig;

/// A setting whose value the estimator cannot use.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("`{key}`: {problem}")]
pub struct InvalidSetting {
    /// `section.key` as in the file (a section that checks itself: its name).
    pub key: &'static str,
    /// The value given and what it must be.
    pub problem: String,
}

/// Checks of one kind over named values.
struct Checks(Vec<InvalidSetting>);

impl Checks {
    fn test(&mut self, key: &'static str, value: f64, ok: bool, expected: &'static str) {
        if !ok {
            self.0.push(InvalidSetting { key, problem: format!("{value} is not {expected}") });
        }
    }

    fn probability(&mut self, key: &'static str, p: f64) {
        self.test(key, p, p > 0.0 && p <= 1.0, "a probability in (0, 1] (1 opens the gate)");
    }

    fn positive(&mut self, key: &'static str, x: f64) {
        self.test(key, x, x.is_finite() && x > 0.0, "finite and above 0");
    }

    fn non_negative(&mut self, key: &'static str, x: f64) {
        self.test(key, x, x.is_finite() && x >= 0.0, "finite and at least 0");
    }

    fn at_least_one(&mut self, key: &'static str, n: usize) {
        self.test(key, n as f64, n >= 1, "at least 1");
    }

    /// A section's own validation, reported under its name.
    fn section<E: std::fmt::Display>(&mut self, key: &'static str, result: Result<(), E>) {
        if let Err(e) = result {
            self.0.push(InvalidSetting { key, problem: e.to_string() });
        }
    }
}

impl RioConfig {
    /// The first setting the estimator cannot use, if any. [`RioConfig::from_toml`] runs
    /// this, and so does the estimator on a configuration built in code.
    pub fn validate(&self) -> Result<(), InvalidSetting> {
        let mut c = Checks(Vec::new());
        let imu = &self.imu;
        c.non_negative("imu.accel_noise_density", imu.accel_noise_density);
        c.non_negative("imu.gyro_noise_density", imu.gyro_noise_density);
        c.non_negative("imu.accel_bias_random_walk", imu.accel_bias_random_walk);
        c.non_negative("imu.gyro_bias_random_walk", imu.gyro_bias_random_walk);
        let radar = &self.radar;
        c.positive("radar.range_sigma_m", radar.range_sigma_m);
        // 0: exact directions (a noise-free simulation).
        c.non_negative("radar.azimuth_sigma_deg", radar.azimuth_sigma_deg);
        c.non_negative("radar.elevation_sigma_deg", radar.elevation_sigma_deg);
        c.positive("radar.doppler_sigma_m_s", radar.doppler_sigma_m_s);
        c.section("preprocess", self.preprocess.validate());
        c.section("doppler_unwrap", self.doppler_unwrap.validate());
        c.section("ransac", self.ransac.validate());
        c.probability("gating.doppler", self.gating.doppler);
        c.probability("gating.trail", self.gating.trail);
        c.probability("gating.landmark", self.gating.landmark);
        c.at_least_one("clones.count", self.clones.count);
        let a = &self.association;
        c.probability("association.gate_probability", a.gate_probability);
        c.non_negative("association.prediction_sigma_m", a.prediction_sigma_m);
        c.non_negative("association.ambiguity_margin", a.ambiguity_margin);
        c.non_negative("association.merge_within", a.merge_within);
        c.at_least_one("trails.promote_after", self.trails.promote_after);
        let l = &self.landmarks;
        c.positive("landmarks.max_calibration_sigma_deg", l.max_calibration_sigma_deg);
        c.positive("landmarks.max_calibration_sigma_m", l.max_calibration_sigma_m);
        c.probability("landmarks.consistency_probability", l.consistency_probability);
        if self.calibration.estimate {
            c.positive("calibration.translation_sigma_m", self.calibration.translation_sigma_m);
            c.positive("calibration.rotation_sigma_deg", self.calibration.rotation_sigma_deg);
            c.probability("calibration.rerun_beyond_probability", self.calibration.rerun_beyond_probability);
            let reruns = self.calibration.max_reruns;
            c.test("calibration.max_reruns", reruns as f64, reruns <= 10, "at most 10 (each is a whole run again)");
        }
        let t = &self.time_offset;
        c.test("time_offset.initial_s", t.initial_s, t.initial_s.is_finite(), "finite");
        if t.estimate {
            c.positive("time_offset.prior_sigma_s", t.prior_sigma_s);
        }
        let w = &self.scan_imu;
        c.test("scan_imu.rate_window_s", w.rate_window_s, (0.0..=1.0).contains(&w.rate_window_s), "in [0, 1] s");
        let a = w.acceleration_window_s;
        c.test("scan_imu.acceleration_window_s", a, (0.0..=2.0).contains(&a), "in [0, 2] s");
        c.non_negative("online.max_scan_delay_s", self.online.max_scan_delay_s);
        if let Some(budget) = self.online.scan_budget_ms {
            c.non_negative("online.scan_budget_ms", budget);
        }
        let z = &self.zero_velocity;
        c.probability("zero_velocity.rest_probability", z.rest_probability);
        c.positive("zero_velocity.doppler_floor_m_s", z.doppler_floor_m_s);
        c.positive("zero_velocity.sigma_m_s", z.sigma_m_s);
        c.probability("zero_velocity.gate_probability", z.gate_probability);
        c.at_least_one("zero_velocity.still_scans", z.still_scans);
        c.non_negative("zero_velocity.accel_shift_floor_m_s2", z.accel_shift_floor_m_s2);
        c.non_negative("zero_velocity.gyro_shift_floor_rad_s", z.gyro_shift_floor_rad_s);
        let b = &self.barometer;
        c.positive("barometer.sigma_m", b.sigma_m);
        c.positive("barometer.window_s", b.window_s);
        c.non_negative("barometer.correlated_sigma_m", b.correlated_sigma_m);
        c.non_negative("barometer.offset_drift_m_per_sqrt_s", b.offset_drift_m_per_sqrt_s);
        c.positive("barometer.huber_k", b.huber_k);
        c.probability("barometer.gate_probability", b.gate_probability);
        c.positive("barometer.reset_after_s", b.reset_after_s);
        c.0.into_iter().next().map_or(Ok(()), Err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid() {
        assert_eq!(RioConfig::default().validate(), Ok(()));
    }

    #[test]
    fn a_percentage_for_a_probability_or_a_zero_sigma_is_named() {
        let mut config = RioConfig::default();
        config.gating.doppler = 99.0;
        let e = config.validate().unwrap_err();
        assert_eq!(e.key, "gating.doppler");
        assert!(e.to_string().contains("`gating.doppler`: 99 is not a probability in (0, 1]"), "{e}");

        let mut config = RioConfig::default();
        config.radar.range_sigma_m = 0.0;
        assert_eq!(config.validate().unwrap_err().key, "radar.range_sigma_m");

        let mut config = RioConfig::default();
        config.imu.gyro_noise_density = f64::NAN;
        assert_eq!(config.validate().unwrap_err().key, "imu.gyro_noise_density");

        let mut config = RioConfig::default();
        config.calibration.max_reruns = 100;
        assert_eq!(config.validate().unwrap_err().key, "calibration.max_reruns");
        config.calibration.max_reruns = 0;
        config.calibration.rerun_beyond_probability = 1.5;
        assert_eq!(config.validate().unwrap_err().key, "calibration.rerun_beyond_probability");
    }

    #[test]
    fn a_section_that_checks_itself_is_reported_under_its_name() {
        let mut config = RioConfig::default();
        config.ransac.min_inliers = 2;
        let e = config.validate().unwrap_err();
        assert_eq!(e.key, "ransac");
        assert!(e.problem.contains("min_inliers"), "{e}");
    }
}
