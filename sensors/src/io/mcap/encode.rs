//! Serialising the records the writer emits, each appended to a byte buffer (a chunk being
//! filled, or what goes to the file next). Layouts as in records.rs and the MCAP spec.

use super::error::McapError;
use super::records::*;

/// A record being appended to `out`: its opcode, a length placeholder, then fields;
/// [`Rec::end`] fills in the length.
struct Rec<'a> {
    out: &'a mut Vec<u8>,
    body_start: usize,
}

impl<'a> Rec<'a> {
    fn begin(out: &'a mut Vec<u8>, opcode: u8) -> Self {
        out.push(opcode);
        out.extend_from_slice(&[0; 8]);
        let body_start = out.len();
        Rec { out, body_start }
    }

    fn u16(&mut self, v: u16) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }

    fn u32(&mut self, v: u32) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }

    fn u64(&mut self, v: u64) -> &mut Self {
        self.out.extend_from_slice(&v.to_le_bytes());
        self
    }

    fn raw(&mut self, b: &[u8]) -> &mut Self {
        self.out.extend_from_slice(b);
        self
    }

    /// Bytes with a u32 length prefix (strings, maps, arrays).
    fn bytes32(&mut self, what: &'static str, b: &[u8]) -> Result<&mut Self, McapError> {
        let n = u32::try_from(b.len()).map_err(|_| McapError::TooLong { what, len: b.len() })?;
        Ok(self.u32(n).raw(b))
    }

    fn end(self) {
        let len = (self.out.len() - self.body_start) as u64;
        self.out[self.body_start - 8..self.body_start].copy_from_slice(&len.to_le_bytes());
    }
}

/// A `Map<uint16, uint64>` body (without its length prefix).
fn map_u16_u64(entries: impl IntoIterator<Item = (u16, u64)>) -> Vec<u8> {
    let mut m = Vec::new();
    for (k, v) in entries {
        m.extend_from_slice(&k.to_le_bytes());
        m.extend_from_slice(&v.to_le_bytes());
    }
    m
}

pub fn header(out: &mut Vec<u8>, profile: &str, library: &str) -> Result<(), McapError> {
    let mut r = Rec::begin(out, OP_HEADER);
    r.bytes32("profile", profile.as_bytes())?.bytes32("library", library.as_bytes())?;
    r.end();
    Ok(())
}

pub fn schema(out: &mut Vec<u8>, id: u16, name: &str, encoding: &str, data: &[u8]) -> Result<(), McapError> {
    let mut r = Rec::begin(out, OP_SCHEMA);
    r.u16(id).bytes32("schema name", name.as_bytes())?;
    r.bytes32("schema encoding", encoding.as_bytes())?.bytes32("schema data", data)?;
    r.end();
    Ok(())
}

/// A Channel with no metadata.
pub fn channel(out: &mut Vec<u8>, id: u16, schema_id: u16, topic: &str, encoding: &str) -> Result<(), McapError> {
    let mut r = Rec::begin(out, OP_CHANNEL);
    r.u16(id).u16(schema_id).bytes32("topic", topic.as_bytes())?;
    r.bytes32("message encoding", encoding.as_bytes())?.u32(0);
    r.end();
    Ok(())
}

/// A Message whose publish time is its log time.
pub fn message(out: &mut Vec<u8>, channel_id: u16, sequence: u32, log_time: u64, data: &[u8]) {
    let mut r = Rec::begin(out, OP_MESSAGE);
    r.u16(channel_id).u32(sequence).u64(log_time).u64(log_time).raw(data);
    r.end();
}

/// What Chunk and Chunk Index records say of a chunk.
#[derive(Clone, Debug)]
pub struct ChunkInfo {
    pub message_start_time: u64,
    pub message_end_time: u64,
    pub uncompressed_size: u64,
    pub compression: &'static str,
    pub compressed_size: u64,
}

pub fn chunk(out: &mut Vec<u8>, c: &ChunkInfo, crc: u32, compressed: &[u8]) {
    let mut r = Rec::begin(out, OP_CHUNK);
    r.u64(c.message_start_time).u64(c.message_end_time).u64(c.uncompressed_size).u32(crc);
    // The compression names are short constants.
    r.u32(c.compression.len() as u32).raw(c.compression.as_bytes());
    r.u64(compressed.len() as u64).raw(compressed);
    r.end();
}

/// A Message Index: (log time, offset in the uncompressed chunk) of each message of a channel.
pub fn message_index(out: &mut Vec<u8>, channel_id: u16, entries: &[(u64, u64)]) -> Result<(), McapError> {
    let mut body = Vec::with_capacity(entries.len() * 16);
    for (t, at) in entries {
        body.extend_from_slice(&t.to_le_bytes());
        body.extend_from_slice(&at.to_le_bytes());
    }
    let mut r = Rec::begin(out, OP_MESSAGE_INDEX);
    r.u16(channel_id).bytes32("message index", &body)?;
    r.end();
    Ok(())
}

/// Where a chunk and its Message Index records are in the file.
#[derive(Clone, Debug)]
pub struct ChunkPlace {
    pub info: ChunkInfo,
    pub chunk_start_offset: u64,
    pub chunk_length: u64,
    /// Channel id -> file offset of its Message Index record.
    pub message_index_offsets: Vec<(u16, u64)>,
    pub message_index_length: u64,
}

pub fn chunk_index(out: &mut Vec<u8>, p: &ChunkPlace) -> Result<(), McapError> {
    let mut r = Rec::begin(out, OP_CHUNK_INDEX);
    r.u64(p.info.message_start_time).u64(p.info.message_end_time);
    r.u64(p.chunk_start_offset).u64(p.chunk_length);
    r.bytes32("message index offsets", &map_u16_u64(p.message_index_offsets.iter().copied()))?;
    r.u64(p.message_index_length);
    r.u32(p.info.compression.len() as u32).raw(p.info.compression.as_bytes());
    r.u64(p.info.compressed_size).u64(p.info.uncompressed_size);
    r.end();
    Ok(())
}

/// What a Statistics record counts (no attachments, no metadata records).
#[derive(Clone, Debug, Default)]
pub struct Statistics {
    pub message_count: u64,
    pub schema_count: u16,
    pub channel_count: u32,
    pub chunk_count: u32,
    pub message_start_time: u64,
    pub message_end_time: u64,
    /// Channel id -> messages on it.
    pub channel_message_counts: Vec<(u16, u64)>,
}

pub fn statistics(out: &mut Vec<u8>, s: &Statistics) -> Result<(), McapError> {
    let mut r = Rec::begin(out, OP_STATISTICS);
    r.u64(s.message_count).u16(s.schema_count).u32(s.channel_count);
    r.u32(0).u32(0).u32(s.chunk_count);
    r.u64(s.message_start_time).u64(s.message_end_time);
    r.bytes32("channel message counts", &map_u16_u64(s.channel_message_counts.iter().copied()))?;
    r.end();
    Ok(())
}

pub fn summary_offset(out: &mut Vec<u8>, group_opcode: u8, group_start: u64, group_length: u64) {
    let mut r = Rec::begin(out, OP_SUMMARY_OFFSET);
    r.raw(&[group_opcode]).u64(group_start).u64(group_length);
    r.end();
}

pub fn data_end(out: &mut Vec<u8>, data_section_crc: u32) {
    let mut r = Rec::begin(out, OP_DATA_END);
    r.u32(data_section_crc);
    r.end();
}

/// The Footer up to (not including) its summary_crc, which covers these bytes too.
pub fn footer_start(out: &mut Vec<u8>, summary_start: u64, summary_offset_start: u64) {
    out.push(OP_FOOTER);
    out.extend_from_slice(&FOOTER_BODY_LEN.to_le_bytes());
    out.extend_from_slice(&summary_start.to_le_bytes());
    out.extend_from_slice(&summary_offset_start.to_le_bytes());
}
