//! The planar Doppler as a stage of rio's estimator (`rio::estimator::ScanStage`,
//! rio/src/estimator/stage.rs; docs/plugin-radar.md, "5. The stage"). On every scan it
//! builds the planar Doppler model (planar_doppler.rs) over the scan's preprocessed
//! points, updates the filter with one row per point, gated alone, and passes the points
//! the gate accepted on as the scan's static points.
//!
//! No RANSAC: rio's 3-point RANSAC needs directions that span 3D, and planar directions
//! are coplanar (every sample is degenerate). The per-point chi-squared gate rejects
//! clutter instead, which works because the IMU keeps the predicted Doppler within a few
//! cm/s between scans.

use crate::planar_doppler::{in_plane_direction, PlanarDoppler};
use eskf::{Result, UpdateReport};
use rio::estimator::{ScanData, ScanStage, StageContext, StageReport, UpdateCounts};
use rio::RioConfig;
use sensors::RadarPoint;

/// The stage's name: its share of a `ScanReport` and its scans.csv prefix.
pub const NAME: &str = "planar_doppler";

/// What the planar Doppler stage is configured with.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarDopplerConfig {
    /// Doppler σ of the radar itself, m/s (`[radar] doppler_sigma`).
    pub doppler_sigma: f64,
    /// Half the vertical beam, rad: the elevations the radar does not report lie within ±this.
    pub max_elevation: f64,
    /// Chi-squared probability of the per-point gate (`[gating] doppler`).
    pub gate_probability: f64,
}

impl PlanarDopplerConfig {
    /// The radar's Doppler σ and gate from `config`, and the beam's half width (rad).
    pub fn from_config(config: &RioConfig, max_elevation: f64) -> Self {
        PlanarDopplerConfig {
            doppler_sigma: config.radar.doppler_sigma_m_s,
            max_elevation,
            gate_probability: config.gating.doppler,
        }
    }
}

/// The planar Doppler stage: its configuration and the rows it has gated so far.
#[derive(Clone, Debug)]
pub struct PlanarDopplerStage {
    config: PlanarDopplerConfig,
    totals: UpdateCounts,
}

impl PlanarDopplerStage {
    pub fn new(config: PlanarDopplerConfig) -> Self {
        PlanarDopplerStage { config, totals: UpdateCounts::default() }
    }

    /// Points accepted and rejected by the gate over every scan so far.
    pub fn totals(&self) -> UpdateCounts {
        self.totals
    }
}

impl ScanStage for PlanarDopplerStage {
    fn name(&self) -> &'static str {
        NAME
    }

    fn process(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()> {
        // Every figure on every scan: scans.csv takes its columns from the first scan.
        report.set("planar_doppler_points", 0.0);
        report.set("planar_doppler_nis", 0.0);
        let (points, dropped): (Vec<RadarPoint>, Vec<RadarPoint>) =
            scan.points.iter().partition(|p| in_plane_direction(p).is_some());
        if !dropped.is_empty() {
            report.warn(format!("{} points without an azimuth left out of the planar Doppler", dropped.len()));
        }
        if points.is_empty() {
            report.note = Some("no point with an azimuth".into());
            return Ok(());
        }
        let (sigma, beam) = (self.config.doppler_sigma, self.config.max_elevation);
        let mut model = PlanarDoppler::new(ctx.blocks, ctx.imu_smoothed.gyro, &points, sigma, beam)?;
        model.probability = self.config.gate_probability;
        let update = ctx.filter.update(&model)?;
        report.updates = rio::stages::counts(&update);
        report.set("planar_doppler_points", points.len() as f64);
        report.set("planar_doppler_nis", mean_accepted_statistic(&update));
        self.totals.accepted += report.updates.accepted;
        self.totals.rejected += report.updates.rejected;
        // The points whose Dopplers agree with the predicted velocity are static: later
        // stages match those (ScanData::detections).
        let accepted = update.groups.iter().filter(|g| g.accepted).map(|g| points[g.first_row]).collect();
        scan.set_static_points(Some(accepted));
        Ok(())
    }
}

/// The mean χ²(1) statistic `r² / S` of the accepted rows (about 1 when the model's noise
/// matches the residuals; 0 when none was accepted).
fn mean_accepted_statistic(update: &UpdateReport) -> f64 {
    let accepted: Vec<f64> = update.groups.iter().filter(|g| g.accepted).map(|g| g.statistic).collect();
    if accepted.is_empty() {
        0.0
    } else {
        accepted.iter().sum::<f64>() / accepted.len() as f64
    }
}
