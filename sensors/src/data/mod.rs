//! Sensor data types shared by every reader, writer, model and plug-in.
//!
//! Frames and units follow docs/conventions.md: the IMU frame is the body
//! frame, the radar frame is x forward (boresight), y left, z up, and the
//! world frame is z up with gravity [0, 0, -9.81] m/s^2.

mod baro_sample;
mod imu_sample;
mod pose;
mod radar_scan;
mod record;

pub use baro_sample::BaroSample;
pub use imu_sample::ImuSample;
pub use pose::{Extrinsics, PoseCovariance, StampedPose};
pub use radar_scan::{RadarPoint, RadarScan};
pub use record::Record;
