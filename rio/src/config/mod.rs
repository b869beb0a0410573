//! Every setting of the estimator, in one serde struct (TOML). Defaults suit a TI
//! AWR1843 on a small drone indoors, as in the paper (docs/rio.md lists them all).

use crate::doppler::ransac::RansacConfig;
use crate::doppler::unwrap::DopplerUnwrapConfig;
use crate::models::{PointNoise, SphericalSigmas};
use crate::preprocess::PointFilterConfig;
use crate::stages::{BarometerConfig, ZeroVelocityConfig};
use sensors::imu::ImuNoise;
use serde::{Deserialize, Serialize};

mod renamed;
mod validate;

pub use renamed::{BothNamesSet, RenamedKey};
pub use validate::InvalidSetting;

/// The whole configuration. Unknown keys are an error, so a typo is never silently ignored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RioConfig {
    /// IMU noise densities and bias random walks. The default is [`drone_imu_noise`]:
    /// a flight controller's MEMS IMU with propeller vibration; a key left out of `[imu]`
    /// keeps its value there (not `ImuNoise::default()`, the datasheet's, ten times lower).
    #[serde(deserialize_with = "imu_over_drone_defaults")]
    pub imu: ImuNoise,
    pub radar: RadarNoiseConfig,
    pub preprocess: PointFilterConfig,
    pub doppler_unwrap: DopplerUnwrapConfig,
    pub ransac: RansacConfig,
    pub gating: GatingConfig,
    pub clones: CloneConfig,
    pub association: AssociationConfig,
    pub trails: TrailConfig,
    pub landmarks: LandmarkConfig,
    pub calibration: CalibrationConfig,
    pub time_offset: TimeOffsetConfig,
    pub scan_imu: ScanImuConfig,
    pub consistency: ConsistencyConfig,
    pub updates: UpdateSwitches,
    pub online: OnlineConfig,
    pub zero_velocity: ZeroVelocityConfig,
    pub barometer: BarometerConfig,
}

impl Default for RioConfig {
    fn default() -> Self {
        RioConfig {
            imu: drone_imu_noise(),
            radar: RadarNoiseConfig::default(),
            preprocess: PointFilterConfig::default(),
            doppler_unwrap: DopplerUnwrapConfig::default(),
            ransac: RansacConfig::default(),
            gating: GatingConfig::default(),
            clones: CloneConfig::default(),
            association: AssociationConfig::default(),
            trails: TrailConfig::default(),
            landmarks: LandmarkConfig::default(),
            calibration: CalibrationConfig::default(),
            time_offset: TimeOffsetConfig::default(),
            scan_imu: ScanImuConfig::default(),
            consistency: ConsistencyConfig::default(),
            updates: UpdateSwitches::default(),
            online: OnlineConfig::default(),
            zero_velocity: ZeroVelocityConfig::default(),
            barometer: BarometerConfig::default(),
        }
    }
}

/// A configuration file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML, an unknown key or a value of the wrong type (the message names it).
    #[error("{0}")]
    Parse(#[from] toml::de::Error),
    /// An old key and its new name both set.
    #[error(transparent)]
    BothNames(#[from] renamed::BothNamesSet),
    /// A value the estimator cannot use (a probability above 1, a σ of 0).
    #[error(transparent)]
    Invalid(#[from] InvalidSetting),
}

/// IMU noise for a small drone in flight: the datasheet densities of a Pixhawk-class
/// MEMS IMU (about 2e-3 m/s²/√Hz, 2e-4 rad/s/√Hz, `ImuNoise::default()`) raised
/// about tenfold for propeller vibration, as flight-tested VIO/RIO configurations do
/// (e.g. VINS-Mono's 0.08 and 0.004 for EuRoC). Accelerometer 0.03 m/s²/√Hz, gyroscope
/// 0.003 rad/s/√Hz, bias random walks 1e-3 m/s³/√Hz and 1e-4 rad/s²/√Hz. A filter
/// that assumes less noise than its IMU has is overconfident; set measured values
/// where you have them.
pub fn drone_imu_noise() -> ImuNoise {
    ImuNoise {
        accel_noise_density: 0.03,
        gyro_noise_density: 0.003,
        accel_bias_random_walk: 1e-3,
        gyro_bias_random_walk: 1e-4,
    }
}

/// An `[imu]` table over [`drone_imu_noise`]: the keys it sets, the rest from there.
fn imu_over_drone_defaults<'de, D: serde::Deserializer<'de>>(d: D) -> Result<ImuNoise, D::Error> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Given {
        accel_noise_density: Option<f64>,
        gyro_noise_density: Option<f64>,
        accel_bias_random_walk: Option<f64>,
        gyro_bias_random_walk: Option<f64>,
    }
    let given = Given::deserialize(d)?;
    let base = drone_imu_noise();
    Ok(ImuNoise {
        accel_noise_density: given.accel_noise_density.unwrap_or(base.accel_noise_density),
        gyro_noise_density: given.gyro_noise_density.unwrap_or(base.gyro_noise_density),
        accel_bias_random_walk: given.accel_bias_random_walk.unwrap_or(base.accel_bias_random_walk),
        gyro_bias_random_walk: given.gyro_bias_random_walk.unwrap_or(base.gyro_bias_random_walk),
    })
}

impl RioConfig {
    /// Parses TOML; unknown keys and wrong types are errors naming the key. Keys renamed
    /// since the previous release are read under their new names ([`RenamedKey`], for the
    /// caller to warn about). Values the estimator cannot use are errors naming them
    /// ([`RioConfig::validate`]).
    pub fn from_toml(text: &str) -> Result<(Self, Vec<RenamedKey>), ConfigError> {
        let mut table: toml::Table = toml::from_str(text)?;
        let renamed = renamed::migrate(&mut table)?;
        let config: RioConfig = table.try_into()?;
        config.validate()?;
        Ok((config, renamed))
    }

    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("the configuration is plain data")
    }

    /// The ablations the paper compares against (docs/rio.md).
    pub fn ablation(mut self, ablation: Ablation) -> Self {
        match ablation {
            Ablation::Full => {}
            Ablation::DopplerOnly => {
                self.updates.trails = false;
                self.updates.landmarks = false;
            }
            Ablation::NoLandmarks => self.updates.landmarks = false,
            Ablation::NoTrails => self.updates.trails = false,
            Ablation::FixedCalibration => self.calibration.estimate = false,
            Ablation::NoBarometer => self.barometer.enabled = false,
        }
        self
    }
}

/// Named variants of the estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Ablation {
    Full,
    /// Doppler velocity updates only (close to EKF-RIO's loosely coupled idea).
    DopplerOnly,
    NoLandmarks,
    NoTrails,
    /// The extrinsics are fixed parameters (the paper's manual calibration).
    FixedCalibration,
    /// The barometer, when the recording has one, is not fused.
    NoBarometer,
}

/// Radar measurement noise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RadarNoiseConfig {
    /// Range σ, m. Default 0.05.
    pub range_sigma_m: f64,
    /// Azimuth σ, degrees. Default 1.5.
    pub azimuth_sigma_deg: f64,
    /// Elevation σ, degrees. Default 3.
    pub elevation_sigma_deg: f64,
    /// Doppler σ, m/s. Default 0.05.
    pub doppler_sigma_m_s: f64,
}

impl Default for RadarNoiseConfig {
    fn default() -> Self {
        RadarNoiseConfig {
            range_sigma_m: 0.05,
            azimuth_sigma_deg: 1.5,
            elevation_sigma_deg: 3.0,
            doppler_sigma_m_s: 0.05,
        }
    }
}

impl RadarNoiseConfig {
    /// `c = vᵀ Σ_u v` of a point across whose direction the radar moves at 1 m/s, (m/s)²:
    /// the geometric mean of the azimuth and elevation variances (the scale of the
    /// direction noise in the Doppler residuals, doppler::noise_level).
    pub fn typical_direction_term(&self) -> f64 {
        self.azimuth_sigma_deg.to_radians() * self.elevation_sigma_deg.to_radians()
    }

    /// The noise of a detection's position, for past trail points and landmark initialisation.
    pub fn point_noise(&self) -> PointNoise {
        PointNoise::Spherical(SphericalSigmas {
            range: self.range_sigma_m,
            azimuth: self.azimuth_sigma_deg.to_radians(),
            elevation: self.elevation_sigma_deg.to_radians(),
        })
    }
}

/// Chi-squared gate probabilities, per update kind (each row is tested alone).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GatingConfig {
    /// Per Doppler point. Default 0.99.
    pub doppler: f64,
    /// Per trail observation. Default 0.99.
    pub trail: f64,
    /// Per landmark observation. Default 0.99.
    pub landmark: f64,
}

impl Default for GatingConfig {
    fn default() -> Self {
        GatingConfig { doppler: 0.99, trail: 0.99, landmark: 0.99 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CloneConfig {
    /// Pose clones kept (the paper's N). Default 7.
    pub count: usize,
}

impl Default for CloneConfig {
    fn default() -> Self {
        CloneConfig { count: 7 }
    }
}

/// How a scan's detections are matched to trails and landmarks (docs/rio.md, "Matching").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AssociationConfig {
    /// Gate: chi-squared probability (3 DOF) of the Mahalanobis distance between a
    /// predicted and a detected point, with both detections' noise and
    /// `prediction_sigma_m`. Default 0.99.
    pub gate_probability: f64,
    /// Isotropic σ added for the uncertainty of the predicted pose, m. Default 0.05.
    pub prediction_sigma_m: f64,
    /// A match is dropped when a rival candidate is within this many squared Mahalanobis
    /// units (no unit) of it. Default 12.
    pub ambiguity_margin: f64,
    /// Detections of one scan closer to each other than this, in squared Mahalanobis
    /// units (no unit) of their configured noise, are one detection to the landmark and
    /// trail stages (rio::matching::merge): a radar reporting several points per object
    /// otherwise makes every match ambiguous. Default 2; 0 turns merging off.
    pub merge_within: f64,
}

impl Default for AssociationConfig {
    fn default() -> Self {
        AssociationConfig {
            gate_probability: 0.99,
            prediction_sigma_m: 0.05,
            ambiguity_margin: 12.0,
            merge_within: 2.0,
        }
    }
}

/// Trails: points tracked across scans before they become landmarks.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrailConfig {
    /// A trail detected in this many consecutive scans becomes a persistent landmark
    /// (scans). Default 7 (the authors' code).
    pub promote_after: usize,
}

impl Default for TrailConfig {
    fn default() -> Self {
        TrailConfig { promote_after: 7 }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LandmarkConfig {
    /// Pool size. Default 25.
    pub capacity: usize,
    /// A landmark not re-observed for this many scans is marginalised. Default none:
    /// landmarks persist until the pool is full, when the least recently seen one makes
    /// room, so a landmark seen on one lap of a room is still there on the next.
    pub max_unseen_scans: Option<u64>,
    /// Trails are promoted only once the estimated extrinsics are this certain (largest
    /// per-axis σ of the rotation, degrees, and of the translation, m): a landmark placed
    /// through a calibration still tens of degrees off would be placed wrongly and, being
    /// persistent, hold the calibration there. Defaults 5 and 0.1 (the default prior, 3°
    /// and 5 cm, promotes at once).
    pub max_calibration_sigma_deg: f64,
    pub max_calibration_sigma_m: f64,
    /// Retire a landmark the first time two detections of one scan fall inside its gate.
    /// Its scatterer then has a neighbour the radar cannot tell from it, and on the scans
    /// where only the neighbour is detected the range update would use the wrong
    /// scatterer without any test noticing (the per-scan ambiguity test sees only
    /// neighbours detected in the same scan). Default true: on simulated flights with
    /// the scatterers' ids known, it cuts wrong landmark associations from 1–10 % to
    /// under 2 % (docs/rio.md, "Where the error comes from").
    pub retire_crowded: bool,
    /// Retire a landmark when the association costs (squared Mahalanobis distances of
    /// prediction and detection) of its latest this-many matches sum beyond the
    /// `consistency_probability` quantile of χ²(3 × this): matched with its own scatterer each cost
    /// is χ²(3); matched with a neighbour, on the scans that miss its own and never show
    /// both (which `retire_crowded` cannot see), the offset inflates them. 0: off.
    /// Default 5 (in simulation it halves the wrong associations that are left, and the
    /// Monte Carlo NEES of seeds 51-100 falls from 3.44 to 3.16; docs/rio.md).
    pub consistency_window: usize,
    /// The probability of that test (no unit): a landmark matched with its own scatterer
    /// passes it with this probability (so is retired by chance in 1 − this of its windows).
    /// Default 0.99.
    pub consistency_probability: f64,
}

impl Default for LandmarkConfig {
    fn default() -> Self {
        LandmarkConfig {
            capacity: 25,
            max_unseen_scans: None,
            max_calibration_sigma_deg: 5.0,
            max_calibration_sigma_m: 0.1,
            retire_crowded: true,
            consistency_window: 5,
            consistency_probability: 0.99,
        }
    }
}

/// The radar-to-IMU extrinsics: estimated online or fixed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CalibrationConfig {
    /// Estimate `t_IR` and `R_IR` online. Default true.
    pub estimate: bool,
    /// Prior σ of the translation per axis, m. Default 0.05.
    pub translation_sigma_m: f64,
    /// Prior σ of the rotation per axis, degrees. Default 3.
    pub rotation_sigma_deg: f64,
    /// `rio run` runs the recording again from the calibration it learnt when the first run
    /// moved it beyond this prior, and again as long as a run's data rule out its start: the
    /// change, in the prior's σ for the first run and in the σ each later run ends with,
    /// beyond the χ² quantile of this probability (6 degrees of freedom). The EKF linearises
    /// about the calibration it starts from: from one far off it can settle confidently
    /// wrong, and the same data from the learnt calibration do not (docs/rio.md, "A
    /// calibration far from its prior"). Default 0.999 (χ² 22.5); 1 never runs again.
    pub rerun_beyond_probability: f64,
    /// At most this many runs after the first (0 to 10). Default 2.
    pub max_reruns: usize,
}

impl Default for CalibrationConfig {
    fn default() -> Self {
        CalibrationConfig {
            estimate: true,
            translation_sigma_m: 0.05,
            rotation_sigma_deg: 3.0,
            rerun_beyond_probability: 0.999,
            max_reruns: 2,
        }
    }
}

/// The radar's time stamps against the IMU's (docs/rio-models.md, "Radar time offset"):
/// a scan stamped `t` was measured at `t + δt` on the IMU's clock. Host receive times,
/// trigger stamps and driver pipelines put `δt` anywhere within about a frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeOffsetConfig {
    /// Estimate `δt` online (a filter block, observed through the Doppler update and the
    /// scan's clone while the radar accelerates). Default false: stamps that are the
    /// measurement times (dataset directories, simulations) need no estimate, and on the
    /// gentle flights measured its precision is 5–7 ms, bounded by the IMU noise assumed
    /// (docs/rio-models.md, "Radar time offset").
    pub estimate: bool,
    /// `δt` to start from (and keep, when not estimated), s. Default 0.
    pub initial_s: f64,
    /// Prior σ of `δt`, s. Default 0.05: half a frame of a 10 Hz radar.
    pub prior_sigma_s: f64,
    /// Estimate `δt` when the recording's scans are timed by a hardware trigger and nothing
    /// places them within their frame (`rio run --radar-frame-offset-ms`): a trigger marks
    /// the start of a radar frame, and the scan is measured during the chirps after it, at
    /// an offset the stamp does not say (the middle of the frame, where the chirps are
    /// uniform). Default true. On the TI recording in shared/data/ti-mmwave-demo, whose
    /// frames take 18.5 ms, the estimate settles at 15.0 ± 3.5 ms, 14.6 ms from the Doppler
    /// update alone (docs/rio-models.md, "Radar time offset").
    pub estimate_when_trigger_timed: bool,
}

impl Default for TimeOffsetConfig {
    fn default() -> Self {
        TimeOffsetConfig { estimate: false, initial_s: 0.0, prior_sigma_s: 0.05, estimate_when_trigger_timed: true }
    }
}

impl TimeOffsetConfig {
    /// The recording's scans are timed by a hardware trigger, `placed_in_frame` whether
    /// something (`--radar-frame-offset-ms`) already puts them within their frame: estimate
    /// `δt` where [`TimeOffsetConfig::estimate_when_trigger_timed`] asks for it. Returns
    /// whether that switched the estimation on.
    pub fn trigger_timed(&mut self, placed_in_frame: bool) -> bool {
        let switch_on = self.estimate_when_trigger_timed && !placed_in_frame && !self.estimate;
        self.estimate |= switch_on;
        switch_on
    }

    /// How far before a scan's stamp its measurement may lie, s (3σ of the prior, or the
    /// fixed offset): a batch run hands scans to the estimator this early.
    pub fn lookahead_s(&self) -> f64 {
        let spread = if self.estimate { 3.0 * self.prior_sigma_s } else { 0.0 };
        (spread - self.initial_s).max(0.0)
    }
}

/// The IMU's readings at a scan's measurement time, where a model needs them rather than
/// the propagation: means over windows centred on the measurement time
/// (rio/src/estimator/imu_window.rs; docs/rio-models.md, "The IMU at a scan"). One sample's
/// noise in a model's Jacobian is errors in the variables: the noise is in the prediction
/// too, and the estimate follows it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ScanImuConfig {
    /// Width of the window for the angular rate, s: the lever arm's velocity `ω × t_IR` in
    /// the Doppler update, and the clone's rate with the time offset estimated. From the
    /// sample at the scan, a consumer gyro (0.003 rad/s/√Hz) shrinks the estimated
    /// translation `t_IR` towards the IMU by half on a gentle flight. Default 0.05; 0: the
    /// sample.
    pub rate_window_s: f64,
    /// Width of the window for the acceleration, s: the time offset's Jacobian in the
    /// Doppler update (only with `time_offset.estimate`). From the sample at the scan, a
    /// consumer accelerometer (0.03 m/s²/√Hz) scatters the offset by 20–30 ms with a σ of
    /// 0.9 ms; a window reaching only into the past biases it by −80 ms and more. Default
    /// 0.5; 0: the sample.
    pub acceleration_window_s: f64,
}

impl Default for ScanImuConfig {
    fn default() -> Self {
        ScanImuConfig { rate_window_s: 0.05, acceleration_window_s: 0.5 }
    }
}

impl ScanImuConfig {
    /// The half widths of the rate's and the acceleration's windows, s (the acceleration's
    /// 0 unless `offset_estimated`: nothing else reads it).
    pub fn half_widths_s(&self, offset_estimated: bool) -> (f64, f64) {
        let acceleration = if offset_estimated { self.acceleration_window_s } else { 0.0 };
        (0.5 * self.rate_window_s, 0.5 * acceleration)
    }

    /// How many seconds of IMU samples after a scan its updates wait for: the wider half
    /// window ([`half_widths_s`](Self::half_widths_s)).
    pub fn lookahead_s(&self, offset_estimated: bool) -> f64 {
        let (rate, acceleration) = self.half_widths_s(offset_estimated);
        rate.max(acceleration)
    }
}

/// How the filter keeps what it cannot observe unobserved (docs/rio.md, "Starting").
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ConsistencyConfig {
    /// Observability-constrained updates (docs/framework.md): the filter keeps the
    /// directions of global position and yaw through every operation and no radar update
    /// gains information along them, as an EKF linearised at changing estimates otherwise
    /// does. Default false: the directions are propagated from the start and never
    /// re-anchored at the estimate, and on noisy flights they drift from it far enough
    /// that the projection removes real velocity information (docs/rio.md, "Starting":
    /// flight-a 0.49 % -> 4.4 %, flight-b diverges); the gauge start alone is the default.
    pub observability_constrained: bool,
}

/// Which updates run (ablations), and how the Doppler update recovers.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UpdateSwitches {
    /// The Doppler update. Default true.
    pub doppler: bool,
    /// Trail-distance updates. Default true.
    pub trails: bool,
    /// Landmark-distance updates. Default true.
    pub landmarks: bool,
    /// How the Doppler velocities enter the filter. Default `bias-compensated` (which hands
    /// over to `direction-calibrated` while the learnt angular noise is beyond what its
    /// first-order attenuation holds); also `per-point` and `direction-calibrated`
    /// (docs/rio-models.md).
    pub doppler_model: DopplerModel,
    /// After this many scans in a row whose (bias-compensated) Doppler update failed its
    /// gate, the velocity is taken to have changed in a way the IMU model does not know (a
    /// touchdown, a collision): its covariance is widened by the size of the innovation and
    /// the scan's update is applied. Without it such a filter rejects every later scan that
    /// would correct it. Only credible scans count (at least 6 RANSAC inliers, and at least
    /// half of the scan's points): a burst of clutter is rejected on its own merits and
    /// must not reset anything. Scans; default 5 (a third of a second at 15 Hz); 0: never.
    pub doppler_reset_after_scans: usize,
}

impl Default for UpdateSwitches {
    fn default() -> Self {
        UpdateSwitches {
            doppler: true,
            trails: true,
            landmarks: true,
            doppler_model: DopplerModel::BiasCompensated,
            doppler_reset_after_scans: 5,
        }
    }
}

/// The form of the Doppler update (docs/rio-models.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DopplerModel {
    /// One row per point (the paper's eq. 7), each gated alone: biased towards zero
    /// velocity in the directions the scan spans least when the directions are noisy.
    PerPoint,
    /// All points compressed into one 3D radar-velocity measurement with the
    /// errors-in-variables bias of the noisy directions removed (models::EgoVelocity);
    /// direction-calibrated while the learnt angular σ has been beyond 2.45 times the
    /// configured for a second, until it is back under twice (docs/rio-models.md, "Beyond
    /// the first order").
    BiasCompensated,
    /// The same 3D measurement with each detection's direction replaced by its expected
    /// true direction under the learnt distribution of measured directions
    /// (doppler::direction_prior): no attenuation left to model.
    DirectionCalibrated,
}

/// Real-time behaviour of [`crate::OnlineEstimator`] (docs/flight-stack.md).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnlineConfig {
    /// How late a scan may arrive (after IMU samples newer than it) and still be fused at
    /// its own time, s. The filter runs this far behind the newest IMU sample; the output
    /// is predicted forward through the buffered samples. Default 0 (no lag: a late scan
    /// is fused at the filter's time, with a warning).
    pub max_scan_delay_s: f64,
    /// Wall-time budget per scan, ms. A scan about to overrun it skips its trail updates,
    /// then its landmark updates (the Doppler update always runs). Default: none.
    pub scan_budget_ms: Option<f64>,
}

impl Default for OnlineConfig {
    fn default() -> Self {
        OnlineConfig { max_scan_delay_s: 0.0, scan_budget_ms: None }
    }
}

#[cfg(test)]
mod renamed_tests {
    use super::*;

    #[test]
    fn old_keys_load_under_their_new_names_with_a_warning() {
        let old = "[trails]\ngate_probability = 0.95\nprediction_sigma = 0.1\npromote_after = 5\n\
                   [radar]\ndoppler_sigma = 0.08\n[gating]\ndoppler_reset_after = 3\n";
        let (config, renamed) = RioConfig::from_toml(old).unwrap();
        assert_eq!(config.association.gate_probability, 0.95);
        assert_eq!(config.association.prediction_sigma_m, 0.1);
        assert_eq!(config.trails.promote_after, 5);
        assert_eq!(config.radar.doppler_sigma_m_s, 0.08);
        assert_eq!(config.updates.doppler_reset_after_scans, 3);
        let names: Vec<String> = renamed.iter().map(|k| k.to_string()).collect();
        assert_eq!(renamed.len(), 4, "{names:?}");
        assert!(names[0].contains("`trails.gate_probability` is now `association.gate_probability`"), "{names:?}");
    }

    #[test]
    fn trigger_timed_scans_switch_the_offset_estimate_on_unless_placed_or_declined() {
        let mut offset = TimeOffsetConfig::default();
        assert!(offset.trigger_timed(false) && offset.estimate);
        assert!(!offset.trigger_timed(false), "already on: nothing switched");
        let mut placed = TimeOffsetConfig::default();
        assert!(!placed.trigger_timed(true) && !placed.estimate);
        let mut declined = TimeOffsetConfig { estimate_when_trigger_timed: false, ..TimeOffsetConfig::default() };
        assert!(!declined.trigger_timed(false) && !declined.estimate);
    }

    #[test]
    fn an_imu_key_left_out_keeps_the_drone_default() {
        let (config, _) = RioConfig::from_toml("[imu]\naccel_noise_density = 0.05\n").unwrap();
        let drone = drone_imu_noise();
        assert_eq!(config.imu, ImuNoise { accel_noise_density: 0.05, ..drone });
        let err = RioConfig::from_toml("[imu]\naccel_noise = 0.05\n").unwrap_err().to_string();
        assert!(err.contains("accel_noise"), "{err}");
    }

    #[test]
    fn both_names_or_an_unknown_key_are_errors_naming_them() {
        let both = "[radar]\ndoppler_sigma = 0.08\ndoppler_sigma_m_s = 0.05\n";
        let err = RioConfig::from_toml(both).unwrap_err().to_string();
        assert!(err.contains("radar.doppler_sigma") && err.contains("radar.doppler_sigma_m_s"), "{err}");
        let typo = "[association]\ngate_probabilty = 0.9\n";
        let err = RioConfig::from_toml(typo).unwrap_err().to_string();
        assert!(err.contains("gate_probabilty"), "{err}");
    }

    #[test]
    fn the_defaults_round_trip_with_no_warning() {
        let (config, renamed) = RioConfig::from_toml(&RioConfig::default().to_toml()).unwrap();
        assert_eq!(config, RioConfig::default());
        assert!(renamed.is_empty());
    }
}
