//! Readers and writers of recordings.
//!
//! Every reader yields the same time-ordered stream of [`Record`](crate::Record)s as an
//! `Iterator<Item = Result<Record, ReadError>>` and keeps a [`ReadReport`] of counters and
//! warnings; see docs/data.md for formats, options and the bad-input policy.

pub mod calibration_toml;
pub mod csv_dataset;
pub mod dataset_writer;
pub mod error;
mod fields;
pub mod ordering;
pub mod report;
pub mod serial;
pub mod states_csv;
pub mod tum;
pub mod units;

pub use calibration_toml::{parse_calibration, read_calibration, write_calibration};
pub use csv_dataset::{DatasetReadOptions, DatasetReader};
pub use dataset_writer::{DatasetWriteOptions, DatasetWriter};
pub use error::{Location, ReadError, ReadErrorKind, WriteError, WriteErrorKind};
pub use report::{ReadReport, Warning};
pub use serial::{open_serial, SerialError, SerialPort};
pub use states_csv::{read_states_csv, StateRow, StatesCsv, StatesCsvWriter};
pub use tum::{parse_tum_line, read_tum, write_tum, TumReader, TumWriter};
pub mod pointcloud2;
pub mod ros;
pub mod ros1_bag;
pub mod ros2_bag;

pub use pointcloud2::{CloudLayout, FieldNames, PointCloud2, PointCloudError, PointField};
pub use ros::{RadarFrame, RosReadOptions, RosWriteOptions, StampSource, TriggerFrame};
pub use ros1_bag::{Ros1BagReader, Ros1BagWriter};
pub use ros2_bag::{is_ros2_bag, open_ros2_bag};
pub mod mcap;
pub mod recording;
pub mod ti_uart;

pub use self::mcap::{McapReader, McapWriter};
pub use recording::{open_recording, RecordReader};
