//! Errors of the readers and writers: each names the file, where in it, and what is wrong.

use crate::io::mcap::McapError;
use crate::io::pointcloud2::PointCloudError;
use crate::io::ros::wire::WireError;
use crate::io::ros1_bag::BagRecordError;
use eskf::Time;
use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem was found.
#[derive(Clone, Debug, PartialEq)]
pub enum Location {
    /// The file as a whole (e.g. it cannot be opened, or a topic is missing).
    File,
    /// A 1-based line of a text file.
    Line(u64),
    /// A byte offset in a binary file.
    Byte(u64),
    /// A message of a bag or MCAP file: its 0-based index in the file, topic and record time.
    Message { index: u64, topic: String, time: Time },
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File => write!(f, "file"),
            Location::Line(l) => write!(f, "line {l}"),
            Location::Byte(b) => write!(f, "byte {b}"),
            Location::Message { index, topic, time } => {
                write!(f, "message {index} on topic {topic} at t={time}")
            }
        }
    }
}

/// What is wrong.
#[derive(Debug, thiserror::Error)]
pub enum ReadErrorKind {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("missing column `{0}`")]
    MissingColumn(String),
    #[error("column `{column}`: cannot parse `{text}` as a number")]
    BadNumber { column: String, text: String },
    #[error("column `{column}`: value {value} is not finite")]
    NonFinite { column: String, value: String },
    #[error("column `{column}`: value {value} is not positive")]
    NonPositive { column: String, value: f64 },
    #[error("column `{column}`: time {time} is before the previous row's {previous} (rows must be time-ordered)")]
    RowOutOfOrder { column: String, time: Time, previous: Time },
    #[error("row has {found} fields, the header has {expected}")]
    RowLength { expected: usize, found: usize },
    #[error("file is truncated: {0}")]
    Truncated(String),
    #[error("corrupt file: {0}")]
    Corrupt(String),
    #[error("topic `{topic}` has type `{found}`, expected `{expected}`")]
    WrongType { topic: String, expected: String, found: String },
    #[error("{0}")]
    TopicSelection(String),
    #[error("cannot decode message: {0}")]
    BadMessage(String),
    /// A message payload that does not decode (ROS 1 or CDR).
    #[error("cannot decode message: {0}")]
    Decode(#[from] WireError),
    /// A sensor_msgs/PointCloud2 whose points cannot be read.
    #[error("cannot decode message: {0}")]
    PointCloud(#[from] PointCloudError),
    /// A ROS 1 bag record that does not parse.
    #[error("corrupt file: {0}")]
    BagRecord(#[from] BagRecordError),
    /// An MCAP record or chunk that does not parse. (An MCAP file that is cut short is
    /// [`ReadErrorKind::Truncated`], as for the other readers.)
    #[error("corrupt file: {0}")]
    Mcap(McapError),
    #[error(
        "{stream} record at t={time} is {late_s:.6} s older than an already emitted record \
         (reorder window {window_s} s)"
    )]
    OutOfOrder { stream: &'static str, time: Time, late_s: f64, window_s: f64 },
    #[error("unsupported: {0}")]
    Unsupported(String),
    #[error("{0}")]
    Invalid(String),
}

impl From<McapError> for ReadErrorKind {
    fn from(e: McapError) -> Self {
        if e.is_truncation() {
            ReadErrorKind::Truncated(e.to_string())
        } else {
            ReadErrorKind::Mcap(e)
        }
    }
}

/// A read error with its file and location. `Display` reads `PATH: LOCATION: WHAT`.
#[derive(Debug, thiserror::Error)]
#[error("{}: {location}: {kind}", path.display())]
pub struct ReadError {
    pub path: PathBuf,
    pub location: Location,
    /// Boxed to keep `Result<_, ReadError>` small.
    #[source]
    pub kind: Box<ReadErrorKind>,
}

impl ReadError {
    pub fn new(path: impl AsRef<Path>, location: Location, kind: ReadErrorKind) -> Self {
        ReadError { path: path.as_ref().to_path_buf(), location, kind: Box::new(kind) }
    }

    pub fn io(path: impl AsRef<Path>, e: std::io::Error) -> Self {
        Self::new(path, Location::File, ReadErrorKind::Io(e))
    }
}

/// A write error with its file.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct WriteError {
    pub path: PathBuf,
    #[source]
    pub kind: Box<WriteErrorKind>,
}

#[derive(Debug, thiserror::Error)]
pub enum WriteErrorKind {
    #[error("{0}")]
    Io(#[from] std::io::Error),
    #[error("{0}")]
    Csv(#[from] csv::Error),
    #[error("{0}")]
    Mcap(#[from] McapError),
    #[error("{0}")]
    Invalid(String),
}

impl WriteError {
    pub fn new(path: impl AsRef<Path>, kind: impl Into<WriteErrorKind>) -> Self {
        WriteError { path: path.as_ref().to_path_buf(), kind: Box::new(kind.into()) }
    }

    pub fn invalid(path: impl AsRef<Path>, msg: impl Into<String>) -> Self {
        Self::new(path, WriteErrorKind::Invalid(msg.into()))
    }
}
