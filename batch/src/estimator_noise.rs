//! Which noise levels the estimator assumes on simulated data.
//!
//! A user does not know their sensors' noise, so the acceptance figures of the built-in
//! flight, `rio montecarlo` and `rio fly` come from the estimator on its own settings
//! ([`EstimatorNoise::Defaults`]), told only what a user derives from their radar's chirp
//! configuration: the Doppler aliasing limit. Telling it the simulator's exact noise
//! ([`EstimatorNoise::Matched`], batch/src/matched.rs) is a consistency reference only.

use crate::matched_estimator_config;
use rio::RioConfig;
use rio_sim::SimConfig;
use serde::Serialize;

/// The estimator's noise model on simulated data.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub enum EstimatorNoise {
    /// The estimator's own settings (`RioConfig::default()` or a configuration file's).
    #[default]
    #[serde(rename = "defaults")]
    Defaults,
    /// The simulator's IMU densities, bias random walks and radar sigmas (`--matched-noise`).
    #[serde(rename = "matched to the simulator")]
    Matched,
}

impl EstimatorNoise {
    /// `true` gives [`EstimatorNoise::Matched`] (a command line's `--matched-noise`).
    pub fn matched_if(matched: bool) -> Self {
        if matched {
            EstimatorNoise::Matched
        } else {
            EstimatorNoise::Defaults
        }
    }

    /// The words of montecarlo.json and the printed summaries.
    pub fn label(self) -> &'static str {
        match self {
            EstimatorNoise::Defaults => "defaults",
            EstimatorNoise::Matched => "matched to the simulator",
        }
    }

    /// `base` as the estimator runs on data simulated with `sim`. Either way it is told the
    /// radar's Doppler aliasing limit unless `base` sets one: a user knows it from the
    /// chirp configuration, and the simulated radar aliases like a configured AWR1843.
    pub fn apply(self, sim: &SimConfig, base: RioConfig) -> RioConfig {
        let mut config = match self {
            EstimatorNoise::Defaults => base,
            EstimatorNoise::Matched => {
                // matched_estimator_config overwrites the limit; a configured one wins.
                let limit = base.doppler_unwrap.unambiguous_velocity_m_s;
                let mut c = matched_estimator_config(sim, base);
                if limit.is_some() {
                    c.doppler_unwrap.unambiguous_velocity_m_s = limit;
                }
                c
            }
        };
        if config.doppler_unwrap.unambiguous_velocity_m_s.is_none() {
            config.doppler_unwrap.unambiguous_velocity_m_s = Some(sim.radar.max_unambiguous_velocity_m_s);
        }
        config
    }
}

impl std::fmt::Display for EstimatorNoise {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.label())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_keep_the_noise_and_learn_only_the_aliasing_limit() {
        let sim = SimConfig::default();
        let c = EstimatorNoise::Defaults.apply(&sim, RioConfig::default());
        let expected = RioConfig::default();
        assert_eq!((c.imu, &c.radar), (expected.imu, &expected.radar));
        assert_eq!(c.doppler_unwrap.unambiguous_velocity_m_s, Some(sim.radar.max_unambiguous_velocity_m_s));
    }

    #[test]
    fn matched_takes_the_simulated_noise_and_a_configured_limit_wins() {
        let sim = SimConfig::default();
        let c = EstimatorNoise::Matched.apply(&sim, RioConfig::default());
        assert_eq!(c.imu, sim.imu.noise);
        assert_eq!(c.radar.range_sigma_m, sim.radar.range_sigma_m);
        let mut base = RioConfig::default();
        base.doppler_unwrap.unambiguous_velocity_m_s = Some(4.0);
        for noise in [EstimatorNoise::Defaults, EstimatorNoise::Matched] {
            assert_eq!(noise.apply(&sim, base.clone()).doppler_unwrap.unambiguous_velocity_m_s, Some(4.0), "{noise}");
        }
    }

    #[test]
    fn labels_are_those_of_montecarlo_json() {
        assert_eq!(serde_json::to_string(&EstimatorNoise::Defaults).unwrap(), "\"defaults\"");
        assert_eq!(serde_json::to_string(&EstimatorNoise::Matched).unwrap(), "\"matched to the simulator\"");
    }
}
