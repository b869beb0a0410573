//! Sensor data types, the IMU process model, and readers and writers of
//! recordings (dataset directories, ROS 1 bags, ROS 2 MCAP files).

pub mod baro;
pub mod data;
pub mod imu;
pub mod io;
pub mod trajectory;

pub use data::{BaroSample, Extrinsics, ImuSample, PoseCovariance, RadarPoint, RadarScan, Record, StampedPose};
pub use eskf::Time;
pub use imu::{propagate, ImuNoise, ImuPropagation, ImuState};
pub use trajectory::Trajectory;
