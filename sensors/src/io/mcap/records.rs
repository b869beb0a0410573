//! MCAP records (<https://mcap.dev/spec>): `opcode u8, length u64, body`, little-endian. Only the
//! records a ROS 2 reader needs are parsed; every other one is skipped by its opcode and length.

use super::error::McapError;

/// The magic at the start and at the end of every MCAP file (major version `0`).
pub const MAGIC: &[u8; 8] = b"\x89MCAP0\r\n";
/// An opcode and a length: the prefix of every record.
pub const PREFIX_LEN: usize = 9;
/// Records longer than this (chunks after decompression too) are taken as corruption, so a
/// corrupt length cannot make the reader allocate without bound.
pub const RECORD_LIMIT: u64 = 1 << 30;
/// The Footer record's body: summary_start, summary_offset_start, summary_crc.
pub const FOOTER_BODY_LEN: u64 = 8 + 8 + 4;

pub const OP_HEADER: u8 = 0x01;
pub const OP_FOOTER: u8 = 0x02;
pub const OP_SCHEMA: u8 = 0x03;
pub const OP_CHANNEL: u8 = 0x04;
pub const OP_MESSAGE: u8 = 0x05;
pub const OP_CHUNK: u8 = 0x06;
pub const OP_MESSAGE_INDEX: u8 = 0x07;
pub const OP_CHUNK_INDEX: u8 = 0x08;
pub const OP_STATISTICS: u8 = 0x0B;
pub const OP_SUMMARY_OFFSET: u8 = 0x0E;
pub const OP_DATA_END: u8 = 0x0F;

/// A record's name, for messages.
pub fn name(opcode: u8) -> &'static str {
    match opcode {
        OP_HEADER => "Header",
        OP_FOOTER => "Footer",
        OP_SCHEMA => "Schema",
        OP_CHANNEL => "Channel",
        OP_MESSAGE => "Message",
        OP_CHUNK => "Chunk",
        OP_MESSAGE_INDEX => "Message Index",
        OP_CHUNK_INDEX => "Chunk Index",
        0x09 => "Attachment",
        0x0A => "Attachment Index",
        OP_STATISTICS => "Statistics",
        0x0C => "Metadata",
        0x0D => "Metadata Index",
        OP_SUMMARY_OFFSET => "Summary Offset",
        OP_DATA_END => "Data End",
        _ => "unknown",
    }
}

/// A chunk as stored: its records, compressed.
#[derive(Debug)]
pub struct Chunk<'a> {
    pub uncompressed_size: u64,
    /// CRC-32 of the uncompressed records; 0 when the writer did not compute it.
    pub uncompressed_crc: u32,
    pub compression: &'a str,
    pub records: &'a [u8],
}

/// The records whose contents the reader uses. (Chunks are opened by [`chunk`]; the Footer is
/// read in summary.rs; Data End and the rest are acted on by their opcode alone.)
#[derive(Debug)]
pub enum Record<'a> {
    Schema {
        id: u16,
        name: &'a str,
    },
    Channel {
        id: u16,
        schema_id: u16,
        topic: &'a str,
        message_encoding: &'a str,
    },
    Message {
        channel_id: u16,
        log_time: u64,
        data: &'a [u8],
    },
    /// Any other record.
    Other,
}

/// Reads the fields of one record body in order.
struct Fields<'a> {
    rest: &'a [u8],
    record: &'static str,
}

impl<'a> Fields<'a> {
    fn take(&mut self, n: usize, field: &'static str) -> Result<&'a [u8], McapError> {
        if n > self.rest.len() {
            return Err(McapError::FieldPastEnd { record: self.record, field });
        }
        let (b, rest) = self.rest.split_at(n);
        self.rest = rest;
        Ok(b)
    }

    fn array<const N: usize>(&mut self, field: &'static str) -> Result<[u8; N], McapError> {
        Ok(self.take(N, field)?.try_into().expect("took N bytes"))
    }

    fn u16(&mut self, field: &'static str) -> Result<u16, McapError> {
        Ok(u16::from_le_bytes(self.array(field)?))
    }

    fn u32(&mut self, field: &'static str) -> Result<u32, McapError> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    fn u64(&mut self, field: &'static str) -> Result<u64, McapError> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    /// Bytes with a u32 length prefix.
    fn bytes32(&mut self, field: &'static str) -> Result<&'a [u8], McapError> {
        let n = self.u32(field)?;
        self.take(n as usize, field)
    }

    /// Bytes with a u64 length prefix.
    fn bytes64(&mut self, field: &'static str) -> Result<&'a [u8], McapError> {
        let n = self.u64(field)?;
        self.take(usize::try_from(n).unwrap_or(usize::MAX), field)
    }

    fn string(&mut self, field: &'static str) -> Result<&'a str, McapError> {
        let b = self.bytes32(field)?;
        std::str::from_utf8(b).map_err(|_| McapError::NotUtf8 { record: self.record, field })
    }
}

/// Parses the body of a record with `opcode`. Trailing bytes are allowed: the format extends
/// records by appending fields.
pub fn parse(opcode: u8, body: &[u8]) -> Result<Record<'_>, McapError> {
    let mut f = Fields { rest: body, record: name(opcode) };
    Ok(match opcode {
        OP_SCHEMA => Record::Schema { id: f.u16("id")?, name: f.string("name")? },
        OP_CHANNEL => Record::Channel {
            id: f.u16("id")?,
            schema_id: f.u16("schema_id")?,
            topic: f.string("topic")?,
            message_encoding: f.string("message_encoding")?,
        },
        OP_MESSAGE => {
            let channel_id = f.u16("channel_id")?;
            let _sequence = f.u32("sequence")?;
            let log_time = f.u64("log_time")?;
            let _publish_time = f.u64("publish_time")?;
            Record::Message { channel_id, log_time, data: f.rest }
        }
        _ => Record::Other,
    })
}

/// Parses the body of a Chunk record.
pub fn chunk(body: &[u8]) -> Result<Chunk<'_>, McapError> {
    let mut f = Fields { rest: body, record: "Chunk" };
    let _start = f.u64("message_start_time")?;
    let _end = f.u64("message_end_time")?;
    Ok(Chunk {
        uncompressed_size: f.u64("uncompressed_size")?,
        uncompressed_crc: f.u32("uncompressed_crc")?,
        compression: f.string("compression")?,
        records: f.bytes64("records")?,
    })
}

/// The first record of `buf` (a chunk's records or the summary section): its opcode, its body
/// and the bytes it takes.
pub fn split(buf: &[u8]) -> Result<(u8, &[u8], usize), McapError> {
    if buf.len() < PREFIX_LEN {
        return Err(McapError::PrefixPastChunkEnd { left: buf.len() as u64 });
    }
    let opcode = buf[0];
    let len = u64::from_le_bytes(buf[1..PREFIX_LEN].try_into().expect("8 bytes"));
    let left = (buf.len() - PREFIX_LEN) as u64;
    if len > left {
        return Err(McapError::PastChunkEnd { record: name(opcode), len, left });
    }
    let end = PREFIX_LEN + len as usize;
    Ok((opcode, &buf[PREFIX_LEN..end], end))
}
