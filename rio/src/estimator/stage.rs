//! Stages: the plug-ins the estimator runs (docs/rio.md, "Stages").
//!
//! A [`ScanStage`] runs on every radar scan, in the order it was registered; the radar's
//! own Doppler, landmark and trail stages are stages like any other (crate::stages). A
//! [`SensorStage`] takes samples of its own sensor (a barometer), queued with the scans
//! and processed at their time. Either owns its configuration, its models and its state
//! blocks; the estimator owns the filter, the IMU, the extrinsics, the clones, the
//! processing budget, the timing and the report.

use super::scan_data::ScanData;
use super::warning::EstimatorWarning;
use super::UpdateCounts;
use crate::models::{PoseBlocks, RadarExtrinsics, RadarGeometry};
use eskf::{BlockId, CloneFifo, Filter, FilterError, Result, Time};
use sensors::imu::ImuBlocks;
use sensors::ImuSample;
use serde::Serialize;
use std::any::Any;

/// The blocks every stage may read: the IMU's, the radar extrinsics and the radar time
/// offset (when estimated).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EstimatorBlocks {
    pub imu: ImuBlocks,
    pub extrinsics: RadarExtrinsics,
    pub time_offset: Option<BlockId<f64>>,
}

impl EstimatorBlocks {
    /// The current IMU pose and the extrinsics: maps points into the radar frame at the
    /// state's time (what a velocity measurement such as the Doppler's reads; position
    /// measurements use [`StageContext::scan_geometry`]).
    pub fn radar_geometry(&self) -> RadarGeometry {
        RadarGeometry { pose: PoseBlocks::of_imu(&self.imu), extrinsics: self.extrinsics }
    }
}

/// What a stage sees of the estimator while it runs.
pub struct StageContext<'a> {
    pub filter: &'a mut Filter,
    pub blocks: &'a EstimatorBlocks,
    /// The stochastic clones of past poses (the current scan's is the newest).
    pub clones: &'a CloneFifo,
    /// The IMU sample at the state's time (interpolated at the scan's measurement time).
    pub imu_sample: ImuSample,
    /// The IMU at the scan's measurement time as the models read it: its rate the mean
    /// over `scan_imu.rate_window_s` centred there (the lever arm's velocity, the clone's
    /// rate), its acceleration the mean over `scan_imu.acceleration_window_s` (the time
    /// offset's Jacobian; `imu_sample`'s when the offset is not estimated). One sample's
    /// noise there is errors in the variables (docs/rio-models.md, "The IMU at a scan").
    pub imu_smoothed: ImuSample,
    /// The IMU samples since the previous scan, oldest first, up to `imu_sample`.
    pub recent_imu: &'a [ImuSample],
    /// Radar scans processed so far, the current one included.
    pub scan_index: u64,
}

impl StageContext<'_> {
    /// The pose at the scan's measurement time: the scan's clone (the newest), which
    /// moves with the radar time offset when that is estimated
    /// (eskf::Filter::clone_blocks_at_offset). Without an estimated offset it is an exact
    /// copy of the current pose, and measuring from it is the same update.
    pub fn scan_pose(&self) -> Result<PoseBlocks> {
        let newest = self.clones.newest().ok_or_else(|| FilterError::model("scan pose", "no clone of the scan"))?;
        PoseBlocks::of_clone(newest)
    }

    /// The scan's pose and the extrinsics: maps points into the radar frame of the scan's
    /// measurement time (ranges, landmarks, past points), so that position measurements
    /// carry the time offset's Jacobian through the clone.
    pub fn scan_geometry(&self) -> Result<RadarGeometry> {
        Ok(RadarGeometry { pose: self.scan_pose()?, extrinsics: self.blocks.extrinsics })
    }
}

/// One stage's share of a report: its updates, its timing and what else it has to say.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StageReport {
    pub name: &'static str,
    /// Rows (points, ranges) accepted and rejected by the gate.
    pub updates: UpdateCounts,
    /// Skipped by the processing budget (`[online] scan_budget_ms`).
    pub skipped: bool,
    /// Wall time, s.
    pub seconds: f64,
    /// Named figures for logs and scans.csv, e.g. ("ransac_inliers", 12.0): each name is a
    /// column, so a stage prefixes them when they could clash with another stage's.
    pub values: Vec<(&'static str, f64)>,
    /// Why the stage did nothing, when it did nothing for a reason worth a column.
    pub note: Option<String>,
    /// Things it had to skip or repair (`Display` puts them in words); a plug-in stage's
    /// own are [`EstimatorWarning::Stage`] ([`warn`](Self::warn)).
    pub warnings: Vec<EstimatorWarning>,
}

impl StageReport {
    pub fn new(name: &'static str) -> Self {
        StageReport { name, ..StageReport::default() }
    }

    /// Sets (or adds) a named figure.
    pub fn set(&mut self, key: &'static str, value: f64) {
        match self.values.iter_mut().find(|(k, _)| *k == key) {
            Some(slot) => slot.1 = value,
            None => self.values.push((key, value)),
        }
    }

    pub fn value(&self, key: &str) -> Option<f64> {
        self.values.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }

    /// Adds a warning of the stage's own, in words: an [`EstimatorWarning::Stage`] under
    /// the stage's name (how a plug-in stage reports what it had to skip or repair).
    pub fn warn(&mut self, message: impl Into<String>) {
        self.warnings.push(EstimatorWarning::Stage { stage: self.name, message: message.into() });
    }
}

/// A stage run on every radar scan. Implement it on a `Clone` type: [`StageBase`] then
/// comes for free.
pub trait ScanStage: StageBase + Send + Sync {
    /// A short name: the report's and scans.csv's prefix (e.g. "doppler").
    fn name(&self) -> &'static str;

    /// Adds the stage's own state blocks when it is registered.
    fn attach(&mut self, _filter: &mut Filter, _blocks: &EstimatorBlocks) -> Result<()> {
        Ok(())
    }

    /// Whether the processing budget may skip this stage on a scan (its state must then
    /// stay as it was: frozen, not lost).
    fn skippable(&self) -> bool {
        false
    }

    /// Processes the scan: reads and extends `scan`, updates the filter.
    fn process(&mut self, ctx: &mut StageContext, scan: &mut ScanData, report: &mut StageReport) -> Result<()>;

    /// Runs after every stage has processed the scan (in registration order), also when
    /// this stage was skipped (`report.skipped`): promotion, retirement.
    fn finish(&mut self, _ctx: &mut StageContext, _scan: &mut ScanData, _report: &mut StageReport) -> Result<()> {
        Ok(())
    }

    /// The filter starts from a rest whose IMU samples are `rest` (the initialisation's):
    /// a stage that detects rest may take it as already seen.
    fn started_at_rest(&mut self, _rest: &[ImuSample]) {}
}

/// What the estimator needs of every scan stage besides its work: implemented for every
/// `Clone` stage.
pub trait StageBase {
    /// The stage, for reading its own state (`estimator.scan_stage::<T>()`).
    fn as_any(&self) -> &dyn Any;
    fn boxed_clone(&self) -> Box<dyn ScanStage>;
}

impl<T: ScanStage + Clone + 'static> StageBase for T {
    fn as_any(&self) -> &dyn Any {
        self
    }

    fn boxed_clone(&self) -> Box<dyn ScanStage> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn ScanStage> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}

/// A stage fed by samples of its own sensor.
pub trait SensorStage: Clone + Send + Sync + 'static {
    type Sample: Clone + Send + Sync + 'static;

    fn name(&self) -> &'static str;

    /// Adds the stage's own state blocks when it is registered.
    fn attach(&mut self, _filter: &mut Filter, _blocks: &EstimatorBlocks) -> Result<()> {
        Ok(())
    }

    /// Processes one sample at the state's time (the estimator propagated to it).
    fn process(&mut self, ctx: &mut StageContext, sample: &Self::Sample, report: &mut StageReport) -> Result<()>;
}

/// The handle [`RioEstimator::add_sensor_stage`](super::RioEstimator::add_sensor_stage)
/// returns: pushes samples to its stage, typed.
pub struct SensorHandle<S: SensorStage> {
    pub(super) index: usize,
    pub(super) marker: std::marker::PhantomData<fn(S::Sample)>,
}

impl<S: SensorStage> Clone for SensorHandle<S> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<S: SensorStage> Copy for SensorHandle<S> {}

/// What one sensor sample did, for logs and counters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SampleReport {
    pub t: Time,
    pub stage: StageReport,
}

/// A sensor stage with its sample type erased, as the estimator stores it.
pub(super) trait ErasedSensorStage: Send + Sync {
    fn name(&self) -> &'static str;
    fn process_any(&mut self, ctx: &mut StageContext, sample: &dyn Any, report: &mut StageReport) -> Result<()>;
    fn as_any(&self) -> &dyn Any;
    fn boxed_clone(&self) -> Box<dyn ErasedSensorStage>;
}

impl<S: SensorStage> ErasedSensorStage for S {
    fn name(&self) -> &'static str {
        SensorStage::name(self)
    }

    fn process_any(&mut self, ctx: &mut StageContext, sample: &dyn Any, report: &mut StageReport) -> Result<()> {
        // The handle types the sample: a mismatch is a bug of the estimator, not of the data.
        let sample = sample.downcast_ref::<S::Sample>().expect("a sensor handle pushes its stage's sample type");
        self.process(ctx, sample, report)
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn boxed_clone(&self) -> Box<dyn ErasedSensorStage> {
        Box::new(self.clone())
    }
}

impl Clone for Box<dyn ErasedSensorStage> {
    fn clone(&self) -> Self {
        self.boxed_clone()
    }
}
