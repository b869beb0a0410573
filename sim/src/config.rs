//! The simulator's settings, loadable from TOML; every field has a default, so an
//! empty file is the default mission.

use super::baro::BaroConfig;
use super::error::{Section, SimError};
use super::imu::ImuConfig;
use super::radar::RadarConfig;
use super::scenario::{MissionConfig, RandomFlightConfig, Scenario};
use super::world::WorldConfig;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Everything that defines a simulation; with the same value it gives the same data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Master seed: the world, random flight, IMU and radar draw from streams derived from it.
    pub seed: u64,
    /// Which flight: "mission" (default) or "random".
    pub scenario: Scenario,
    /// Time stamp of the first sample, s (e.g. 1700000000 to mimic Unix-time recordings).
    pub start_time_s: f64,
    /// Turns off the noise of every sensor (same as `imu.noise_free`, `radar.noise_free` and
    /// `baro.noise_free`).
    pub noise_free: bool,
    pub world: WorldConfig,
    pub radar: RadarConfig,
    pub imu: ImuConfig,
    pub baro: BaroConfig,
    pub mission: MissionConfig,
    pub random_flight: RandomFlightConfig,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 1,
            scenario: Scenario::Mission,
            start_time_s: 0.0,
            noise_free: false,
            world: WorldConfig::default(),
            radar: RadarConfig::default(),
            imu: ImuConfig::default(),
            baro: BaroConfig::default(),
            mission: MissionConfig::default(),
            random_flight: RandomFlightConfig::default(),
        }
    }
}

impl SimConfig {
    /// The default config of `scenario` with `seed`.
    pub fn scenario(scenario: Scenario, seed: u64) -> Self {
        SimConfig { scenario, seed, ..Default::default() }
    }

    pub fn from_toml_str(text: &str) -> Result<Self, SimError> {
        let cfg: SimConfig = toml::from_str(text)?;
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn from_toml_file(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|source| SimError::Read { path: path.display().to_string(), source })?;
        Self::from_toml_str(&text)
    }

    /// The config as TOML (written next to a simulated dataset, to reproduce it).
    pub fn to_toml_string(&self) -> String {
        // Plain data of numbers, strings and tables: serialisation cannot fail.
        toml::to_string(self).unwrap_or_default()
    }

    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let t = self.start_time_s;
        Section("").check(t.is_finite() && t.abs() < 9.0e9, "start_time_s", "finite and within +-9e9 s", t)?;
        self.world.validate()?;
        self.radar.validate()?;
        self.imu.validate()?;
        self.baro.validate()?;
        match self.scenario {
            Scenario::Mission => self.mission.validate()?,
            Scenario::Random => self.random_flight.validate()?,
        }
        Ok(())
    }

    /// The radar settings in effect (the master noise switch applied).
    pub fn effective_radar(&self) -> RadarConfig {
        RadarConfig { noise_free: self.radar.noise_free || self.noise_free, ..self.radar.clone() }
    }

    /// The barometer settings in effect (the master noise switch applied).
    pub fn effective_baro(&self) -> BaroConfig {
        BaroConfig { noise_free: self.baro.noise_free || self.noise_free, ..self.baro.clone() }
    }

    /// The IMU settings in effect (the master noise switch applied).
    pub fn effective_imu(&self) -> ImuConfig {
        ImuConfig { noise_free: self.imu.noise_free || self.noise_free, ..self.imu.clone() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::SimConfigError;

    #[test]
    fn toml_round_trip_and_partial_files() {
        let cfg = SimConfig { seed: 9, scenario: Scenario::Random, start_time_s: 1.7e9, ..Default::default() };
        assert_eq!(SimConfig::from_toml_str(&cfg.to_toml_string()).unwrap(), cfg);
        let partial =
            SimConfig::from_toml_str("seed = 4\nscenario = \"random\"\n[radar]\nclutter_fraction = 0.2\n").unwrap();
        assert_eq!(partial.seed, 4);
        assert_eq!(partial.radar.clutter_fraction, 0.2);
        assert_eq!(partial.radar.rate_hz, 15.0);
        assert_eq!(SimConfig::from_toml_str("").unwrap(), SimConfig::default());
        let baro = SimConfig::from_toml_str("[baro]\nenabled = false\n").unwrap();
        assert!(!baro.baro.enabled && baro.baro.rate_hz == 50.0);
    }

    #[test]
    fn bad_settings_are_errors_not_panics() {
        let e = SimConfig::from_toml_str("[radar]\nrate_hz = -1.0\n").unwrap_err();
        assert!(
            matches!(&e, SimError::Config(SimConfigError::OutOfRange { section: "radar", setting: "rate_hz", value, .. }) if *value == -1.0),
            "{e}"
        );
        assert_eq!(e.to_string(), "invalid simulator config: radar: rate_hz must be positive, got -1");
        assert!(matches!(SimConfig::from_toml_str("scenario = \"loop\"\n"), Err(SimError::Parse(_))));
        assert!(matches!(SimConfig::from_toml_str("[radar]\nratehz = 1.0\n"), Err(SimError::Parse(_))));
        let e = SimConfig::from_toml_str("start_time_s = 1e300\n").unwrap_err();
        assert!(matches!(
            &e,
            SimError::Config(SimConfigError::OutOfRange { section: "", setting: "start_time_s", .. })
        ));
        assert!(e.to_string().starts_with("invalid simulator config: start_time_s must be finite"), "{e}");
        assert!(matches!(SimConfig::from_toml_str("[baro]\nrate_hz = 0.0\n"), Err(SimError::Config(_))));
        assert!(SimConfig::from_toml_file("/nonexistent/sim.toml").is_err());
    }
}
