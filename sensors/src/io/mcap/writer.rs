//! An MCAP writer for ROS 2 recordings: profile `ros2`, ros2msg schemas, CDR messages.
//!
//! Messages go into zstd-compressed chunks of about 768 KiB, each followed by its Message Index
//! records. After the Data End record comes a summary section (Schema, Channel, Statistics and
//! Chunk Index records, grouped by opcode), Summary Offset records and the Footer, so readers
//! that seek (the MCAP tools, rosbags) find every message without a pass over the file.

use super::chunk::{compress, WRITE_COMPRESSION};
use super::encode::{self, ChunkInfo, ChunkPlace, Statistics};
use super::error::McapError;
use super::records::*;
use crate::data::Record;
use crate::io::error::{WriteError, WriteErrorKind};
use crate::io::ros::convert::RosEncoder;
use crate::io::ros::msgs::MsgKind;
use crate::io::ros::wire::Dialect;
use crate::io::ros::RosWriteOptions;
use eskf::Time;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Uncompressed chunk size at which a chunk is closed (the mcap tools' default too).
const CHUNK_SIZE: usize = 768 * 1024;
const PROFILE: &str = "ros2";
const LIBRARY: &str = "rio sensors";
const DIALECT: Dialect = Dialect::Cdr { big_endian: false };

/// The file, with the write position and a running CRC-32 (of the data section, then of the
/// summary section and Footer).
struct Out {
    w: BufWriter<File>,
    pos: u64,
    crc: crc32fast::Hasher,
}

impl Out {
    fn write(&mut self, b: &[u8]) -> std::io::Result<()> {
        self.w.write_all(b)?;
        self.crc.update(b);
        self.pos += b.len() as u64;
        Ok(())
    }

    /// The CRC of what was written since the last call.
    fn take_crc(&mut self) -> u32 {
        std::mem::take(&mut self.crc).finalize()
    }
}

/// The chunk being filled.
#[derive(Default)]
struct OpenChunk {
    records: Vec<u8>,
    /// Earliest and latest message log time.
    times: Option<(u64, u64)>,
    /// Channel id -> (log time, offset in `records`) of its messages.
    index: BTreeMap<u16, Vec<(u64, u64)>>,
}

/// Records kept for the summary section.
#[derive(Default)]
struct Summary {
    schemas: Vec<u8>,
    channels: Vec<u8>,
    chunk_indexes: Vec<u8>,
    stats: Statistics,
    channel_counts: BTreeMap<u16, u64>,
}

struct Channel {
    id: u16,
    kind: MsgKind,
    sequence: u32,
}

/// Writes records (or raw CDR messages) into an MCAP file.
pub struct McapWriter {
    path: PathBuf,
    out: Out,
    enc: RosEncoder,
    schemas: HashMap<&'static str, u16>,
    channels: HashMap<String, Channel>,
    chunk: OpenChunk,
    summary: Summary,
}

impl McapWriter {
    pub fn create(path: impl AsRef<Path>, opts: &RosWriteOptions) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let f = File::create(&path).map_err(|e| WriteError::new(&path, e))?;
        let mut w = McapWriter {
            out: Out { w: BufWriter::with_capacity(1 << 20, f), pos: 0, crc: crc32fast::Hasher::new() },
            path,
            enc: RosEncoder::new(opts, DIALECT),
            schemas: HashMap::new(),
            channels: HashMap::new(),
            chunk: OpenChunk::default(),
            summary: Summary::default(),
        };
        let mut start = MAGIC.to_vec();
        encode::header(&mut start, PROFILE, LIBRARY).map_err(|e| w.err(e))?;
        w.out.write(&start).map_err(|e| w.err(e))?;
        Ok(w)
    }

    fn err(&self, e: impl Into<WriteErrorKind>) -> WriteError {
        WriteError::new(&self.path, e)
    }

    pub fn write(&mut self, r: &Record) -> Result<(), WriteError> {
        for m in self.enc.encode(r) {
            self.write_message(&m.topic, m.kind, m.time, &m.data)?;
        }
        Ok(())
    }

    /// Writes one CDR message (with its encapsulation header).
    pub fn write_message(&mut self, topic: &str, kind: MsgKind, time: Time, data: &[u8]) -> Result<(), WriteError> {
        let (id, sequence) = self.channel(topic, kind)?;
        let log_time = time.0.max(0) as u64;
        let c = &mut self.chunk;
        c.index.entry(id).or_default().push((log_time, c.records.len() as u64));
        encode::message(&mut c.records, id, sequence, log_time, data);
        c.times = Some(c.times.map_or((log_time, log_time), |(a, b)| (a.min(log_time), b.max(log_time))));
        let s = &mut self.summary;
        s.stats.message_count += 1;
        *s.channel_counts.entry(id).or_default() += 1;
        if self.chunk.records.len() >= CHUNK_SIZE {
            self.flush_chunk().map_err(|e| self.err(e))?;
        }
        Ok(())
    }

    /// The channel of `topic` and the message's sequence number; a new channel (and schema)
    /// goes into the chunk before its first message and into the summary.
    fn channel(&mut self, topic: &str, kind: MsgKind) -> Result<(u16, u32), WriteError> {
        if let Some(c) = self.channels.get_mut(topic) {
            if c.kind != kind {
                return Err(WriteError::invalid(&self.path, format!("topic {topic} already has another type")));
            }
            c.sequence = c.sequence.wrapping_add(1);
            return Ok((c.id, c.sequence));
        }
        let schema = self.schema(kind)?;
        let id = next_id(self.channels.len(), "channels").map_err(|e| self.err(e))?;
        let mut rec = Vec::new();
        encode::channel(&mut rec, id, schema, topic, "cdr").map_err(|e| self.err(e))?;
        self.chunk.records.extend_from_slice(&rec);
        self.summary.channels.extend_from_slice(&rec);
        self.channels.insert(topic.to_string(), Channel { id, kind, sequence: 0 });
        Ok((id, 0))
    }

    fn schema(&mut self, kind: MsgKind) -> Result<u16, WriteError> {
        if let Some(&id) = self.schemas.get(kind.ros2_name()) {
            return Ok(id);
        }
        let id = next_id(self.schemas.len(), "schemas").map_err(|e| self.err(e))?;
        let mut rec = Vec::new();
        let definition = kind.definition(DIALECT);
        encode::schema(&mut rec, id, kind.ros2_name(), "ros2msg", definition.as_bytes()).map_err(|e| self.err(e))?;
        self.chunk.records.extend_from_slice(&rec);
        self.summary.schemas.extend_from_slice(&rec);
        self.schemas.insert(kind.ros2_name(), id);
        Ok(id)
    }

    /// Writes the open chunk, compressed, then its Message Index records; keeps its Chunk Index.
    fn flush_chunk(&mut self) -> Result<(), WriteErrorKind> {
        let c = std::mem::take(&mut self.chunk);
        if c.records.is_empty() {
            return Ok(());
        }
        let compressed = compress(&c.records);
        let (start, end) = c.times.unwrap_or((0, 0));
        let info = ChunkInfo {
            message_start_time: start,
            message_end_time: end,
            uncompressed_size: c.records.len() as u64,
            compression: WRITE_COMPRESSION,
            compressed_size: compressed.len() as u64,
        };
        let mut buf = Vec::with_capacity(compressed.len() + 64);
        encode::chunk(&mut buf, &info, crc32fast::hash(&c.records), &compressed);
        let chunk_start_offset = self.out.pos;
        let chunk_length = buf.len() as u64;
        self.out.write(&buf)?;
        buf.clear();
        let mut offsets = Vec::with_capacity(c.index.len());
        for (&channel, entries) in &c.index {
            offsets.push((channel, self.out.pos + buf.len() as u64));
            encode::message_index(&mut buf, channel, entries)?;
        }
        self.out.write(&buf)?;
        let place = ChunkPlace {
            info,
            chunk_start_offset,
            chunk_length,
            message_index_offsets: offsets,
            message_index_length: buf.len() as u64,
        };
        encode::chunk_index(&mut self.summary.chunk_indexes, &place)?;
        self.summary.stats.chunk_count += 1;
        let s = &mut self.summary.stats;
        s.message_start_time = if s.chunk_count == 1 { start } else { s.message_start_time.min(start) };
        s.message_end_time = s.message_end_time.max(end);
        Ok(())
    }

    /// Closes the last chunk; writes Data End, the summary section, Summary Offsets and the Footer.
    pub fn finish(mut self) -> Result<(), WriteError> {
        self.finish_inner().map_err(|e| self.err(e))
    }

    fn finish_inner(&mut self) -> Result<(), WriteErrorKind> {
        self.flush_chunk()?;
        let mut buf = Vec::new();
        encode::data_end(&mut buf, self.out.take_crc());
        self.out.write(&buf)?;
        self.out.take_crc();
        let summary_start = self.out.pos;
        let offsets = self.write_summary()?;
        let summary_offset_start = self.out.pos;
        buf.clear();
        for (opcode, start, len) in offsets {
            encode::summary_offset(&mut buf, opcode, start, len);
        }
        encode::footer_start(&mut buf, summary_start, summary_offset_start);
        self.out.write(&buf)?;
        let crc = self.out.take_crc();
        self.out.write(&crc.to_le_bytes())?;
        self.out.write(MAGIC)?;
        self.out.w.flush()?;
        Ok(())
    }

    /// The summary section's groups; returns (opcode, start, length) of each.
    fn write_summary(&mut self) -> Result<Vec<(u8, u64, u64)>, WriteErrorKind> {
        let s = &mut self.summary;
        s.stats.schema_count = self.schemas.len() as u16;
        s.stats.channel_count = self.channels.len() as u32;
        s.stats.channel_message_counts = s.channel_counts.iter().map(|(&k, &v)| (k, v)).collect();
        let mut stats = Vec::new();
        encode::statistics(&mut stats, &s.stats)?;
        // Channels before Statistics, as the spec asks of a file with channel message counts.
        let groups = [
            (OP_SCHEMA, std::mem::take(&mut s.schemas)),
            (OP_CHANNEL, std::mem::take(&mut s.channels)),
            (OP_STATISTICS, stats),
            (OP_CHUNK_INDEX, std::mem::take(&mut s.chunk_indexes)),
        ];
        let mut offsets = Vec::new();
        for (opcode, bytes) in groups.iter().filter(|(_, b)| !b.is_empty()) {
            offsets.push((*opcode, self.out.pos, bytes.len() as u64));
            self.out.write(bytes)?;
        }
        Ok(offsets)
    }
}

/// The id after `used` ids: ids start at 1 (a schema id of 0 means "no schema").
fn next_id(used: usize, what: &'static str) -> Result<u16, McapError> {
    u16::try_from(used + 1).map_err(|_| McapError::TooManyIds { what })
}
