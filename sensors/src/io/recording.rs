//! One entry point for any recording: a dataset directory, a ROS 2 bag directory, a `.bag` or a
//! `.mcap` file.

use super::csv_dataset::{DatasetReadOptions, DatasetReader};
use super::error::{Location, ReadError, ReadErrorKind};
use super::mcap::McapReader;
use super::report::ReadReport;
use super::ros::RosReadOptions;
use super::ros1_bag::Ros1BagReader;
use super::ros2_bag::{is_ros2_bag, open_ros2_bag};
use crate::data::{Extrinsics, Record};
use std::path::Path;

/// What every reader offers besides iteration.
pub trait RecordReader: Iterator<Item = Result<Record, ReadError>> {
    /// The radar-to-IMU extrinsics to start from, where the recording has them.
    fn extrinsics(&self) -> Option<Extrinsics>;
    /// Counters and warnings so far (complete once the iterator has ended).
    fn report(&self) -> &ReadReport;
}

impl RecordReader for DatasetReader {
    fn extrinsics(&self) -> Option<Extrinsics> {
        DatasetReader::extrinsics(self)
    }
    fn report(&self) -> &ReadReport {
        DatasetReader::report(self)
    }
}

impl RecordReader for Ros1BagReader {
    fn extrinsics(&self) -> Option<Extrinsics> {
        Ros1BagReader::extrinsics(self)
    }
    fn report(&self) -> &ReadReport {
        Ros1BagReader::report(self)
    }
}

impl RecordReader for McapReader {
    fn extrinsics(&self) -> Option<Extrinsics> {
        McapReader::extrinsics(self)
    }
    fn report(&self) -> &ReadReport {
        McapReader::report(self)
    }
}

/// Opens a directory with metadata.yaml as a ROS 2 bag (its MCAP files as one stream), another
/// directory as a dataset, `*.bag` as a ROS 1 bag and `*.mcap` as MCAP. For a dataset directory
/// only `reorder_window_ns` and `ground_truth` of `opts` apply.
pub fn open_recording(path: impl AsRef<Path>, opts: &RosReadOptions) -> Result<Box<dyn RecordReader>, ReadError> {
    let path = path.as_ref();
    if is_ros2_bag(path) {
        return Ok(Box::new(open_ros2_bag(path, opts)?));
    }
    if path.is_dir() {
        let o = DatasetReadOptions { reorder_window_ns: opts.reorder_window_ns, ground_truth: opts.ground_truth };
        return Ok(Box::new(DatasetReader::open(path, &o)?));
    }
    match path.extension().and_then(|e| e.to_str()) {
        Some("bag") => Ok(Box::new(Ros1BagReader::open(path, opts)?)),
        Some("mcap") => Ok(Box::new(McapReader::open(path, opts)?)),
        _ => Err(ReadError::new(
            path,
            Location::File,
            ReadErrorKind::Unsupported(
                "expected a dataset directory, a ROS 2 bag directory (metadata.yaml), a .bag or a .mcap file".into(),
            ),
        )),
    }
}
