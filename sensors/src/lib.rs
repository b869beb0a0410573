//! Sensor data types, the IMU process model, and readers and writers of
//! recordings (dataset directories, ROS 1 bags, ROS 2 MCAP files).

pub mod data;
pub mod io;

pub use data::{Extrinsics, ImuSample, RadarPoint, RadarScan, Record, StampedPose};
pub use eskf::Time;
