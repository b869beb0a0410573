//! The channel list of an MCAP file: from its summary section when it has one (a seek to the
//! Footer and one read), else from a pass over the file. A summary that is missing, does not
//! match its CRC or does not parse is no error here: the pass over the file then finds the
//! channels, and reports what is wrong with the data itself.

use super::error::McapError;
use super::linear::Linear;
use super::records::{self, *};
use crate::io::error::{ReadError, ReadErrorKind};
use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;

/// A channel: its topic, its schema's name (the ROS 2 type) and its message encoding.
#[derive(Clone, Debug)]
pub struct ChannelInfo {
    pub topic: String,
    pub schema: String,
    pub encoding: String,
}

/// Channel id -> channel.
pub type Channels = HashMap<u16, ChannelInfo>;

/// Schema and Channel records as they come, in file order.
#[derive(Default)]
pub struct ChannelTable {
    schemas: HashMap<u16, String>,
    pub channels: Channels,
}

impl ChannelTable {
    /// Takes note of a Schema or Channel record; other records are ignored.
    pub fn note(&mut self, r: &Record<'_>) {
        match *r {
            Record::Schema { id, name } => {
                self.schemas.insert(id, name.to_string());
            }
            Record::Channel { id, schema_id, topic, message_encoding } => {
                let schema = self.schemas.get(&schema_id).cloned().unwrap_or_default();
                let c = ChannelInfo { topic: topic.into(), schema, encoding: message_encoding.into() };
                self.channels.insert(id, c);
            }
            _ => {}
        }
    }

    pub fn clear(&mut self) {
        self.schemas.clear();
        self.channels.clear();
    }
}

/// The channels of the file at `path`.
pub fn channels(path: &Path) -> Result<Channels, ReadError> {
    match from_summary(path) {
        Some(c) if !c.is_empty() => Ok(c),
        _ => scan(path),
    }
}

/// A pass over the whole file. A file cut short (a recorder that was killed) keeps the
/// channels found up to the cut: the stream then reads its records and reports the cut.
fn scan(path: &Path) -> Result<Channels, ReadError> {
    let mut lin = Linear::open(path)?;
    let mut t = ChannelTable::default();
    loop {
        match lin.advance() {
            Ok(true) => t.note(&lin.record()?),
            Ok(false) => break,
            Err(e) if matches!(*e.kind, ReadErrorKind::Truncated(_)) => break,
            Err(e) => return Err(e),
        }
    }
    Ok(t.channels)
}

/// The Footer: magic, opcode and length, summary_start, summary_offset_start, summary_crc, magic.
const FOOTER_LEN: u64 = PREFIX_LEN as u64 + FOOTER_BODY_LEN + 8;

/// Schemas and channels from the summary section, if the file has a sound one.
fn from_summary(path: &Path) -> Option<Channels> {
    let mut f = File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    let footer_at = len.checked_sub(FOOTER_LEN).filter(|&at| at >= 8)?;
    let footer = read_at(&mut f, footer_at, FOOTER_LEN)?;
    let summary_start = footer_summary_start(&footer)?;
    let summary_offset_start = u64::from_le_bytes(footer[17..25].try_into().ok()?);
    let crc = u32::from_le_bytes(footer[25..29].try_into().ok()?);
    if summary_start < 8 || summary_start >= footer_at || footer_at - summary_start > RECORD_LIMIT {
        return None;
    }
    // The summary, the summary offsets and the Footer up to its CRC, which covers all of them.
    let covered = read_at(&mut f, summary_start, footer_at - summary_start + 25)?;
    if crc != 0 && crc32fast::hash(&covered) != crc {
        return None;
    }
    let summary_end = match summary_offset_start {
        0 => footer_at,
        s if (summary_start..=footer_at).contains(&s) => s,
        _ => return None,
    };
    parse_summary(&covered[..(summary_end - summary_start) as usize]).ok()
}

/// summary_start of a Footer (with its magic on either side checked), if it is one.
fn footer_summary_start(footer: &[u8]) -> Option<u64> {
    let body_len = u64::from_le_bytes(footer[1..9].try_into().ok()?);
    let ok = footer[0] == OP_FOOTER && body_len == FOOTER_BODY_LEN && &footer[29..] == MAGIC;
    ok.then(|| u64::from_le_bytes(footer[9..17].try_into().expect("8 bytes")))
}

fn read_at(f: &mut File, at: u64, n: u64) -> Option<Vec<u8>> {
    f.seek(SeekFrom::Start(at)).ok()?;
    let mut buf = vec![0u8; usize::try_from(n).ok()?];
    f.read_exact(&mut buf).ok()?;
    Some(buf)
}

fn parse_summary(mut buf: &[u8]) -> Result<Channels, McapError> {
    let mut t = ChannelTable::default();
    while !buf.is_empty() {
        let (opcode, body, n) = records::split(buf)?;
        if matches!(opcode, OP_SCHEMA | OP_CHANNEL) {
            t.note(&records::parse(opcode, body)?);
        }
        buf = &buf[n..];
    }
    Ok(t.channels)
}
