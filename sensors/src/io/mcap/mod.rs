//! ROS 2 MCAP files: a streaming reader and a writer, with CDR framing.

pub mod cdr;
pub mod reader;
pub mod writer;

pub use reader::McapReader;
pub use writer::McapWriter;
