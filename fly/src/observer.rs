//! The one place the closed loop talks to the estimator: initialisation at rest on the
//! ground, IMU and scans in, the state at the newest IMU time out.
//!
//! Scans reach the estimator late (faults.rs), so it is [`rio::OnlineEstimator`]: the
//! filter runs `max_scan_delay_s` behind the newest IMU sample and fuses each scan at its
//! own time; the controller gets the filter state predicted forward through the buffered
//! IMU samples (strapdown), with the bias-corrected body rate.

use eskf::Time;
use nalgebra::Vector3;
use rio::{EstimatorWarning, OnlineEstimator, RioConfig};
use sensors::imu::{define_world_frame, init_from_rest, ImuState, RestInitConfig};
use sensors::{Extrinsics, ImuSample, RadarScan};

/// What the controller gets: the estimate at the newest IMU time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateEstimate {
    pub t: Time,
    pub state: ImuState,
    /// Body rate with the gyro bias removed, rad/s.
    pub angular_velocity: Vector3<f64>,
}

/// The estimator behind a fusion horizon.
pub struct Observer {
    core: OnlineEstimator,
    start: Time,
    too_late: usize,
    scans_fused: usize,
}

impl Observer {
    /// Starts from IMU samples at rest on the ground: roll, pitch and biases from the rest
    /// period (as `rio run` does); the known start pose defines the world frame
    /// (sensors::imu::define_world_frame).
    pub fn from_rest(
        config: &RioConfig,
        rest: &[ImuSample],
        start_position: Vector3<f64>,
        start_yaw: f64,
        extrinsics: &Extrinsics,
        max_scan_delay_s: f64,
    ) -> eskf::Result<Self> {
        if !(max_scan_delay_s.is_finite() && (0.0..=10.0).contains(&max_scan_delay_s)) {
            return Err(eskf::FilterError::model("fly", "max_scan_delay_s must be in [0, 10] s"));
        }
        // The detector measures the noise in the data; the filter's densities are its floor.
        let (mut init, period) = init_from_rest(rest, &config.imu, &RestInitConfig::default())
            .map_err(|e| eskf::FilterError::model("initialisation", e.to_string()))?;
        define_world_frame(&mut init, start_position, start_yaw);
        let first = ImuSample { t: init.t, ..rest[period.last] };
        let mut config = config.clone();
        config.online.max_scan_delay_s = max_scan_delay_s;
        let mut core = OnlineEstimator::new(config, &init, first, extrinsics)?;
        core.filter_mut().started_at_rest(&rest[period.first..=period.last]);
        Ok(Observer { core, start: init.t, too_late: 0, scans_fused: 0 })
    }

    /// The time the estimate starts at.
    pub fn start_time(&self) -> Time {
        self.start
    }

    /// Takes one IMU sample (later than the previous one; others are skipped).
    pub fn push_imu(&mut self, sample: ImuSample) -> eskf::Result<()> {
        self.scans_fused += self.core.push_imu(sample)?.len();
        Ok(())
    }

    /// Takes one scan; one older than the filter's time (later than the horizon) is
    /// discarded and counted: fusing it at the wrong time would do more harm than good.
    pub fn push_scan(&mut self, scan: RadarScan) {
        if scan.t < self.core.filter().time() {
            self.too_late += 1;
        } else {
            self.core.push_scan(scan);
        }
    }

    pub fn latest(&self) -> StateEstimate {
        let out = self.core.latest();
        StateEstimate { t: out.t, state: out.state, angular_velocity: out.angular_velocity }
    }

    /// Scans discarded for arriving after the horizon.
    pub fn too_late(&self) -> usize {
        self.too_late
    }

    /// Scans the filter has fused so far.
    pub fn scans_fused(&self) -> usize {
        self.scans_fused
    }

    pub fn extrinsics(&self) -> Extrinsics {
        self.core.filter().extrinsics()
    }

    /// The estimator's warnings about the IMU stream, drained.
    pub fn take_warnings(&mut self) -> Vec<EstimatorWarning> {
        self.core.take_warnings()
    }
}
