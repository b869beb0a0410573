//! The estimator's stages (crate::estimator::stage): the radar's, one per file, and
//! what they share.
//!
//! | file | stage |
//! |---|---|
//! | [`doppler`] | unwrap, RANSAC, static points, the Doppler update, the learnt radar noise |
//! | [`landmarks`] | persistent landmarks: predict, associate, range update, promote, retire |
//! | [`trails`] | points tracked across scans: predict, associate, range update, grow |
//! | [`zero_velocity`] | a zero-velocity update when the scan's Dopplers say the radar rests |
//! | [`barometer`] | a sensor stage: the height from static pressure, with the barometer's offset |

pub mod barometer;
pub mod doppler;
pub mod landmarks;
pub mod trails;
pub mod zero_velocity;

pub use barometer::{BarometerConfig, BarometerStage};
pub use doppler::{DopplerStage, DopplerStageConfig};
pub use landmarks::{LandmarkStage, LandmarkStageConfig, LandmarkTrack};
pub use trails::{TrailStage, TrailStageConfig};
pub use zero_velocity::{ZeroVelocityConfig, ZeroVelocityStage};

use crate::config::RioConfig;
use crate::estimator::{ScanStage, UpdateCounts};
use crate::matching::associate::UncertainPoint;
use crate::models::PointNoise;
use eskf::{Result, UpdateReport};
use nalgebra::Matrix3;
use sensors::RadarPoint;

/// The radar stages `config` asks for, in the order they run: Doppler (finds the static
/// points), zero velocity (when they are still), landmarks (take their detections
/// first), trails (the rest).
pub fn radar_stages(config: &RioConfig) -> Vec<Box<dyn ScanStage>> {
    let mut stages: Vec<Box<dyn ScanStage>> =
        vec![Box::new(DopplerStage::new(DopplerStageConfig::from_config(config)))];
    if config.zero_velocity.enabled {
        stages.push(Box::new(ZeroVelocityStage::new(config.zero_velocity.clone())));
    }
    stages.push(Box::new(LandmarkStage::new(LandmarkStageConfig::from_config(config))));
    stages.push(Box::new(TrailStage::new(TrailStageConfig::from_config(config))));
    stages
}

/// How predicted points are matched with detections (`[association]`; docs/rio.md, "Matching").
#[derive(Clone, Debug, PartialEq)]
pub struct Matching {
    /// The χ²(3) quantile of the association gate.
    pub gate: f64,
    /// Isotropic covariance added for the predicted pose's uncertainty, m².
    pub prediction_covariance: Matrix3<f64>,
    pub ambiguity_margin: f64,
}

impl Matching {
    pub fn from_config(config: &RioConfig) -> Self {
        Matching {
            gate: eskf::chi2::quantile_cached(config.association.gate_probability, 3),
            prediction_covariance: Matrix3::identity() * config.association.prediction_sigma_m.powi(2),
            ambiguity_margin: config.association.ambiguity_margin,
        }
    }
}

/// Detections with their position covariance, for association.
pub fn detection_uncertainty(points: &[RadarPoint], noise: &PointNoise) -> Result<Vec<UncertainPoint>> {
    points
        .iter()
        .map(|d| Ok(UncertainPoint { point: d.position, covariance: noise.covariance(&d.position)? }))
        .collect()
}

/// A filter update's accepted and rejected gating groups.
pub fn counts(r: &UpdateReport) -> UpdateCounts {
    UpdateCounts { accepted: r.accepted_groups(), rejected: r.rejected_groups() }
}
