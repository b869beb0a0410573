//! The radar-inertial odometry estimator (paper section III).
//!
//! IMU samples propagate the state; each radar scan is processed at its own time
//! (the estimator waits for the first IMU sample after the scan and interpolates):
//!
//! ```text
//! scan --> preprocess --> clone the current pose into the FIFO
//!      --> Doppler: unwrap aliasing, RANSAC inliers, per-point update (eq. 7)
//!      --> associate detections with landmarks, then with trails (predicted into
//!          the current radar frame, Mahalanobis gate, mutual nearest neighbours)
//!      --> landmark-distance updates (eqs. 4, 6), trail-distance updates (eqs. 3, 5)
//!      --> promote long trails to landmarks; retire unseen landmarks
//!      --> report
//! ```
//! docs/rio.md describes every step and its configuration.

mod excitation;
mod imu_window;
mod queue;
mod report;
mod scan;
mod scan_data;
pub mod stage;
pub mod timing;
mod warning;

pub use report::{ScanReport, UpdateCounts};
pub use scan_data::ScanData;
pub use stage::{
    EstimatorBlocks, SampleReport, ScanStage, SensorHandle, SensorStage, StageBase, StageContext, StageReport,
};
pub use timing::{DurationHistogram, EstimatorTiming, Quantiles};
pub use warning::EstimatorWarning;

use crate::config::RioConfig;
use crate::models::{Calibration, RadarExtrinsics};
use eskf::{CloneFifo, Filter, Result, Time};
use imu_window::ImuWindow;
use nalgebra::{DMatrix, Vector3};
use queue::Pending;
use sensors::imu::{ImuBlocks, ImuInit, ImuProcessModel, ImuState};
use sensors::{Extrinsics, ImuSample, RadarScan};
use stage::ErasedSensorStage;

/// IMU intervals longer than this are reported (the propagation still runs).
const IMU_GAP_WARNING_S: f64 = 0.05;

/// The estimator: a filter with IMU, calibration and clone blocks, and the stages that
/// update it (crate::stages has the radar's).
#[derive(Clone)]
pub struct RioEstimator {
    config: RioConfig,
    filter: Filter,
    blocks: EstimatorBlocks,
    process: ImuProcessModel,
    clones: CloneFifo,
    scan_stages: Vec<Box<dyn ScanStage>>,
    /// Smoothed wall time of each scan stage, s (the processing budget's look-ahead).
    stage_costs: Vec<f64>,
    sensor_stages: Vec<Box<dyn ErasedSensorStage>>,
    sample_reports: Vec<SampleReport>,
    /// The latest IMU sample the state has been propagated to.
    last_imu: ImuSample,
    /// The IMU samples since the previous scan (StageContext::recent_imu).
    recent_imu: Vec<ImuSample>,
    /// The IMU samples around a scan's measurement time (`[scan_imu]`).
    imu_window: ImuWindow,
    /// Their mean at the current scan's measurement time (StageContext::imu_smoothed).
    smoothed_imu: ImuSample,
    pending: Pending,
    scan_index: u64,
    warnings: Vec<EstimatorWarning>,
    timing: EstimatorTiming,
}

impl RioEstimator {
    /// A filter starting at `init` (its time and the IMU sample at that time) with the
    /// radar extrinsics `extrinsics` (the initial guess when calibration is estimated),
    /// running the radar stages `config` asks for (crate::stages::radar_stages).
    pub fn new(config: RioConfig, init: &ImuInit, first_sample: ImuSample, extrinsics: &Extrinsics) -> Result<Self> {
        let stages = crate::stages::radar_stages(&config);
        Self::with_stages(config, init, first_sample, extrinsics, stages)
    }

    /// The same, running `stages` on every scan, in this order. A configuration that
    /// fails [`RioConfig::validate`] is a `FilterError::Model` named "configuration".
    pub fn with_stages(
        config: RioConfig,
        init: &ImuInit,
        first_sample: ImuSample,
        extrinsics: &Extrinsics,
        stages: Vec<Box<dyn ScanStage>>,
    ) -> Result<Self> {
        config.validate().map_err(|e| eskf::FilterError::model("configuration", e.to_string()))?;
        let mut filter = Filter::new();
        let blocks = add_blocks(&mut filter, &config, init, extrinsics)?;
        let clones = CloneFifo::new(
            "clone",
            &[blocks.imu.position.any(), blocks.imu.orientation.any()],
            config.clones.count.max(1),
        );
        let (rate_half, acceleration_half) = config.scan_imu.half_widths_s(config.time_offset.estimate);
        let imu_window = ImuWindow::new(rate_half, acceleration_half);
        let mut est = RioEstimator {
            process: ImuProcessModel::new(blocks.imu, config.imu),
            config,
            filter,
            blocks,
            clones,
            scan_stages: Vec::new(),
            stage_costs: Vec::new(),
            sensor_stages: Vec::new(),
            sample_reports: Vec::new(),
            last_imu: ImuSample { t: init.t, ..first_sample },
            recent_imu: Vec::new(),
            imu_window,
            smoothed_imu: ImuSample { t: init.t, ..first_sample },
            pending: Pending::default(),
            scan_index: 0,
            warnings: Vec::new(),
            timing: EstimatorTiming::default(),
        };
        for stage in stages {
            est.add_scan_stage(stage)?;
        }
        Ok(est)
    }

    /// Appends a stage to those run on every scan (it adds its blocks now).
    pub fn add_scan_stage(&mut self, mut stage: Box<dyn ScanStage>) -> Result<()> {
        stage.attach(&mut self.filter, &self.blocks)?;
        self.scan_stages.push(stage);
        self.stage_costs.push(0.0);
        Ok(())
    }

    /// The filter starts from a rest whose IMU samples are `rest` (the initialisation's):
    /// the stages that detect rest take it as seen (stages::zero_velocity).
    pub fn started_at_rest(&mut self, rest: &[ImuSample]) {
        for stage in &mut self.scan_stages {
            stage.started_at_rest(rest);
        }
    }

    /// Registers a stage fed by its own sensor; push its samples with the handle.
    pub fn add_sensor_stage<S: SensorStage>(&mut self, mut stage: S) -> Result<SensorHandle<S>> {
        stage.attach(&mut self.filter, &self.blocks)?;
        self.sensor_stages.push(Box::new(stage));
        Ok(SensorHandle { index: self.sensor_stages.len() - 1, marker: std::marker::PhantomData })
    }

    /// The first scan stage of type `T`, to read its state.
    pub fn scan_stage<T: 'static>(&self) -> Option<&T> {
        self.scan_stages.iter().find_map(|s| s.as_any().downcast_ref::<T>())
    }

    /// The first sensor stage of type `T`, to read its state.
    pub fn sensor_stage<T: 'static>(&self) -> Option<&T> {
        self.sensor_stages.iter().find_map(|s| s.as_any().downcast_ref::<T>())
    }

    /// The names of the scan stages, in the order they run.
    pub fn scan_stage_names(&self) -> Vec<&'static str> {
        self.scan_stages.iter().map(|s| s.name()).collect()
    }

    pub fn config(&self) -> &RioConfig {
        &self.config
    }

    /// The blocks every stage reads.
    pub fn blocks(&self) -> &EstimatorBlocks {
        &self.blocks
    }

    /// The time the state refers to.
    pub fn time(&self) -> Time {
        self.last_imu.t
    }

    /// The IMU sample the state was last propagated with (its time is the state's).
    pub fn last_imu(&self) -> ImuSample {
        self.last_imu
    }

    /// The nominal IMU state.
    pub fn imu_state(&self) -> ImuState {
        self.blocks.imu.read(self.filter.state()).expect("the IMU blocks live as long as the estimator")
    }

    /// The current extrinsics estimate (or the fixed value).
    pub fn extrinsics(&self) -> Extrinsics {
        self.blocks.extrinsics.read(self.filter.state()).expect("the calibration blocks live as long as the estimator")
    }

    /// The 15 x 15 covariance of the IMU error state [δp, δθ, δv, δb_a, δb_g].
    pub fn imu_covariance(&mut self) -> DMatrix<f64> {
        self.filter.covariance_of(&self.blocks.imu.all()).expect("the IMU blocks are estimated")
    }

    /// Standard deviations of the extrinsics (translation m, rotation rad), if estimated.
    pub fn extrinsics_sigmas(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        let t = self.filter.sigmas(self.blocks.extrinsics.translation).ok()?;
        let r = self.filter.sigmas(self.blocks.extrinsics.rotation).ok()?;
        Some((Vector3::from_column_slice(&t), Vector3::from_column_slice(&r)))
    }

    /// The filter, read-only: its state and layout. The estimator alone changes it.
    ///
    /// ```compile_fail
    /// fn misuse(est: &mut rio::RioEstimator) {
    ///     let _: &mut eskf::Filter = est.filter(); // no mutable access to the filter
    /// }
    /// ```
    pub fn filter(&self) -> &Filter {
        &self.filter
    }

    /// The filter's covariance, read-only and up to date.
    pub fn covariance(&mut self) -> eskf::CovarianceView<'_> {
        self.filter.covariance()
    }

    /// The covariance of `blocks` (in the order given, cross terms included).
    pub fn covariance_of(&mut self, blocks: &[eskf::AnyBlockId]) -> Result<nalgebra::DMatrix<f64>> {
        self.filter.covariance_of(blocks)
    }

    /// The radar time offset `δt`, s: a scan stamped `t` was measured at `t + δt`.
    pub fn radar_time_offset(&self) -> f64 {
        match self.blocks.time_offset {
            Some(id) => *self.filter.state().get(id).expect("the time-offset block lives as long as the estimator"),
            None => self.config.time_offset.initial_s,
        }
    }

    /// The filter's standard deviation of the radar time offset, s (0 when not estimated).
    pub fn radar_time_offset_sigma(&self) -> Result<f64> {
        match self.blocks.time_offset {
            Some(id) => Ok(self.filter.sigmas(id)?[0]),
            None => Ok(0.0),
        }
    }

    /// The IMU time at which `scan` was measured (its stamp plus the time offset).
    pub fn measurement_time(&self, scan: &RadarScan) -> Time {
        scan.t.plus_seconds(self.radar_time_offset())
    }

    /// What the estimator's work has cost so far: per IMU propagation and per radar scan,
    /// timed around the estimator's own calls.
    pub fn timing(&self) -> &EstimatorTiming {
        &self.timing
    }

    /// Warnings about the IMU stream (gaps, out-of-order or non-finite samples), drained.
    pub fn take_warnings(&mut self) -> Vec<EstimatorWarning> {
        std::mem::take(&mut self.warnings)
    }

    /// What the sensor stages did with their samples since the last call, drained.
    pub fn take_sample_reports(&mut self) -> Vec<SampleReport> {
        std::mem::take(&mut self.sample_reports)
    }

    /// Sensor-stage samples processed but not yet drained by [`take_sample_reports`](Self::take_sample_reports).
    pub fn sample_reports_waiting(&self) -> usize {
        self.sample_reports.len()
    }
}

/// The stages and the context they run with, borrowed apart from one estimator.
struct StageParts<'a> {
    scan_stages: &'a mut [Box<dyn ScanStage>],
    stage_costs: &'a mut [f64],
    sensor_stages: &'a mut [Box<dyn ErasedSensorStage>],
    ctx: StageContext<'a>,
}

impl RioEstimator {
    /// The stages beside what they see of the estimator (StageContext).
    fn stage_parts(&mut self) -> StageParts<'_> {
        StageParts {
            scan_stages: &mut self.scan_stages,
            stage_costs: &mut self.stage_costs,
            sensor_stages: &mut self.sensor_stages,
            ctx: StageContext {
                filter: &mut self.filter,
                blocks: &self.blocks,
                clones: &self.clones,
                imu_sample: self.last_imu,
                imu_smoothed: self.smoothed_imu,
                recent_imu: &self.recent_imu,
                scan_index: self.scan_index,
            },
        }
    }
}

/// The IMU, extrinsics and time-offset blocks `config` asks for, added to `filter`.
fn add_blocks(
    filter: &mut Filter,
    config: &RioConfig,
    init: &ImuInit,
    extrinsics: &Extrinsics,
) -> Result<EstimatorBlocks> {
    let imu = ImuBlocks::add_to(filter, init)?;
    let calibration = if config.calibration.estimate {
        Calibration::Estimated {
            translation_sigma: config.calibration.translation_sigma_m,
            rotation_sigma: config.calibration.rotation_sigma_deg.to_radians(),
        }
    } else {
        Calibration::Fixed
    };
    let extrinsics = RadarExtrinsics::add_to(filter, extrinsics, calibration)?;
    if config.consistency.observability_constrained {
        constrain_gauge(filter, &imu, &init.state)?;
    }
    let offset = &config.time_offset;
    let time_offset = if offset.estimate {
        Some(filter.add_block("radar time offset", offset.initial_s, &[offset.prior_sigma_s])?)
    } else {
        None
    };
    Ok(EstimatorBlocks { imu, extrinsics, time_offset })
}

/// The unobservable directions of radar-inertial odometry (docs/framework.md,
/// "Observability-constrained update"): a global translation moves the position,
/// `δp = I`, and a global rotation `δψ` about world z moves the position by `e_z × p`,
/// the velocity by `e_z × v` and the body-frame orientation error by `R_WIᵀ e_z`
/// (right perturbation). Biases and extrinsics do not move; clones and landmarks get
/// their rows from the filter as they are added.
fn constrain_gauge(filter: &mut Filter, imu: &ImuBlocks, state: &ImuState) -> Result<()> {
    let ez = Vector3::z();
    let mut position = DMatrix::<f64>::zeros(3, 4);
    position.view_mut((0, 0), (3, 3)).fill_with_identity();
    position.view_mut((0, 3), (3, 1)).copy_from(&ez.cross(&state.p));
    let mut orientation = DMatrix::<f64>::zeros(3, 4);
    orientation.view_mut((0, 3), (3, 1)).copy_from(&state.q.inverse_transform_vector(&ez));
    let mut velocity = DMatrix::<f64>::zeros(3, 4);
    velocity.view_mut((0, 3), (3, 1)).copy_from(&ez.cross(&state.v));
    filter.set_unobservable_directions(&[
        (imu.position.any(), position),
        (imu.orientation.any(), orientation),
        (imu.velocity.any(), velocity),
    ])
}

/// The IMU sample at `t` between `a` and `b`, linearly interpolated.
pub(super) fn interpolate(a: &ImuSample, b: &ImuSample, t: Time) -> ImuSample {
    let span = b.t.seconds_since(a.t);
    let s = if span > 0.0 { (t.seconds_since(a.t) / span).clamp(0.0, 1.0) } else { 1.0 };
    ImuSample { t, accel: a.accel.lerp(&b.accel, s), gyro: a.gyro.lerp(&b.gyro, s) }
}
