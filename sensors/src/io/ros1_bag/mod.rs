//! ROS 1 bags (format v2.0): a streaming reader and a writer.

pub mod error;
pub mod reader;
pub mod records;
pub mod writer;

pub use error::BagRecordError;
pub use reader::Ros1BagReader;
pub use writer::Ros1BagWriter;
