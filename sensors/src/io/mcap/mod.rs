//! ROS 2 MCAP files (<https://mcap.dev/spec>): a streaming reader and a writer, with CDR
//! framing. Our own implementation of the format, with pure-Rust zstd and lz4.

pub mod cdr;
mod chunk;
mod encode;
pub mod error;
mod linear;
pub mod reader;
mod records;
mod summary;
pub mod writer;

pub use error::McapError;
pub use reader::McapReader;
pub use writer::McapWriter;
