//! What the ROS 1 bag and MCAP readers and writers share: message layouts, the two wire
//! formats, options, and the conversion between messages and records.

pub mod convert;
pub mod msgs;
pub mod options;
pub mod trigger;
pub mod wire;

pub use options::{RadarFrame, RosReadOptions, RosWriteOptions, StampSource, TriggerFrame};
