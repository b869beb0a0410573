//! A ROS 1 bag (v2.0) writer with the layout `rosbag record` produces: uncompressed chunks,
//! each followed by its index data records, then the connection and chunk info records of
//! the index section, and the bag header rewritten with `index_pos` at the end.

use super::records::*;
use crate::data::Record;
use crate::io::error::WriteError;
use crate::io::ros::convert::RosEncoder;
use crate::io::ros::msgs::MsgKind;
use crate::io::ros::wire::Dialect;
use crate::io::ros::RosWriteOptions;
use eskf::Time;
use std::collections::{BTreeMap, HashMap, HashSet};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Chunks are closed once their content exceeds this (rosbag's default).
pub const CHUNK_THRESHOLD: usize = 768 * 1024;

struct ChunkInfo {
    pos: u64,
    start: Time,
    end: Time,
    counts: BTreeMap<u32, u32>,
}

/// Writes records (or raw messages) into a bag.
pub struct Ros1BagWriter {
    path: PathBuf,
    w: BufWriter<File>,
    pos: u64,
    enc: RosEncoder,
    /// conn id -> (topic, kind), and topic -> conn id.
    conns: Vec<(String, MsgKind)>,
    by_topic: HashMap<String, u32>,
    chunk: Vec<u8>,
    chunk_conns: HashSet<u32>,
    chunk_index: BTreeMap<u32, Vec<(Time, u32)>>,
    chunk_times: Option<(Time, Time)>,
    infos: Vec<ChunkInfo>,
}

fn connection_record(id: u32, topic: &str, kind: MsgKind) -> (Vec<u8>, Vec<u8>) {
    let h = encode_fields(&[("op", &[OP_CONNECTION]), ("conn", &id.to_le_bytes()), ("topic", topic.as_bytes())]);
    let def = kind.definition(Dialect::Ros1);
    let d = encode_fields(&[
        ("topic", topic.as_bytes()),
        ("type", kind.ros1_name().as_bytes()),
        ("md5sum", kind.md5sum().as_bytes()),
        ("message_definition", def.as_bytes()),
        ("callerid", b"/rio"),
        ("latching", b"0"),
    ]);
    (h, d)
}

impl Ros1BagWriter {
    pub fn create(path: impl AsRef<Path>, opts: &RosWriteOptions) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let f = File::create(&path).map_err(|e| WriteError::new(&path, e))?;
        let mut w = Ros1BagWriter {
            path,
            w: BufWriter::new(f),
            pos: 0,
            enc: RosEncoder::new(opts, Dialect::Ros1),
            conns: Vec::new(),
            by_topic: HashMap::new(),
            chunk: Vec::new(),
            chunk_conns: HashSet::new(),
            chunk_index: BTreeMap::new(),
            chunk_times: None,
            infos: Vec::new(),
        };
        w.put(MAGIC)?;
        let header = w.bag_header(0);
        w.put(&header)?;
        Ok(w)
    }

    fn bag_header(&self, index_pos: u64) -> Vec<u8> {
        let h = encode_fields(&[
            ("op", &[OP_BAG_HEADER]),
            ("index_pos", &index_pos.to_le_bytes()),
            ("conn_count", &(self.conns.len() as u32).to_le_bytes()),
            ("chunk_count", &(self.infos.len() as u32).to_le_bytes()),
        ]);
        let pad = vec![b' '; BAG_HEADER_LEN.saturating_sub(h.len())];
        let mut out = Vec::new();
        push_record(&mut out, &h, &pad);
        out
    }

    fn put(&mut self, b: &[u8]) -> Result<(), WriteError> {
        self.w.write_all(b).map_err(|e| WriteError::new(&self.path, e))?;
        self.pos += b.len() as u64;
        Ok(())
    }

    /// Writes one record as its messages (a scan may be preceded by a trigger header).
    pub fn write(&mut self, r: &Record) -> Result<(), WriteError> {
        for m in self.enc.encode(r) {
            self.write_message(&m.topic, m.kind, m.time, &m.data)?;
        }
        Ok(())
    }

    /// Writes one serialized ROS 1 message.
    pub fn write_message(&mut self, topic: &str, kind: MsgKind, time: Time, data: &[u8]) -> Result<(), WriteError> {
        let id = match self.by_topic.get(topic) {
            Some(&id) => {
                if self.conns[id as usize].1 != kind {
                    return Err(WriteError::invalid(&self.path, format!("topic {topic} already has another type")));
                }
                id
            }
            None => {
                let id = self.conns.len() as u32;
                self.conns.push((topic.into(), kind));
                self.by_topic.insert(topic.into(), id);
                id
            }
        };
        if self.chunk_conns.insert(id) {
            let (h, d) = connection_record(id, topic, kind);
            push_record(&mut self.chunk, &h, &d);
        }
        let offset = self.chunk.len() as u32;
        let h = encode_fields(&[("op", &[OP_MSG_DATA]), ("conn", &id.to_le_bytes()), ("time", &time_bytes(time))]);
        push_record(&mut self.chunk, &h, data);
        self.chunk_index.entry(id).or_default().push((time, offset));
        self.chunk_times = Some(match self.chunk_times {
            None => (time, time),
            Some((a, b)) => (a.min(time), b.max(time)),
        });
        if self.chunk.len() >= CHUNK_THRESHOLD {
            self.close_chunk()?;
        }
        Ok(())
    }

    fn close_chunk(&mut self) -> Result<(), WriteError> {
        let Some((start, end)) = self.chunk_times.take() else { return Ok(()) };
        let pos = self.pos;
        let h = encode_fields(&[
            ("op", &[OP_CHUNK]),
            ("compression", b"none"),
            ("size", &(self.chunk.len() as u32).to_le_bytes()),
        ]);
        let mut rec = Vec::with_capacity(self.chunk.len() + 64);
        push_record(&mut rec, &h, &self.chunk);
        let mut counts = BTreeMap::new();
        for (conn, entries) in std::mem::take(&mut self.chunk_index) {
            let h = encode_fields(&[
                ("op", &[OP_INDEX_DATA]),
                ("ver", &1u32.to_le_bytes()),
                ("conn", &conn.to_le_bytes()),
                ("count", &(entries.len() as u32).to_le_bytes()),
            ]);
            let mut d = Vec::with_capacity(entries.len() * 12);
            for (t, off) in &entries {
                d.extend_from_slice(&time_bytes(*t));
                d.extend_from_slice(&off.to_le_bytes());
            }
            push_record(&mut rec, &h, &d);
            counts.insert(conn, entries.len() as u32);
        }
        self.put(&rec)?;
        self.infos.push(ChunkInfo { pos, start, end, counts });
        self.chunk.clear();
        self.chunk_conns.clear();
        Ok(())
    }

    /// Closes the last chunk, writes the index section and the final bag header.
    pub fn finish(mut self) -> Result<(), WriteError> {
        self.close_chunk()?;
        let index_pos = self.pos;
        let mut rec = Vec::new();
        for (id, (topic, kind)) in self.conns.iter().enumerate() {
            let (h, d) = connection_record(id as u32, topic, *kind);
            push_record(&mut rec, &h, &d);
        }
        for ci in &self.infos {
            let h = encode_fields(&[
                ("op", &[OP_CHUNK_INFO]),
                ("ver", &1u32.to_le_bytes()),
                ("chunk_pos", &ci.pos.to_le_bytes()),
                ("start_time", &time_bytes(ci.start)),
                ("end_time", &time_bytes(ci.end)),
                ("count", &(ci.counts.len() as u32).to_le_bytes()),
            ]);
            let mut d = Vec::new();
            for (c, n) in &ci.counts {
                d.extend_from_slice(&c.to_le_bytes());
                d.extend_from_slice(&n.to_le_bytes());
            }
            push_record(&mut rec, &h, &d);
        }
        self.put(&rec)?;
        let header = self.bag_header(index_pos);
        let p = self.path.clone();
        let io = |e| WriteError::new(&p, e);
        self.w.seek(SeekFrom::Start(MAGIC.len() as u64)).map_err(io)?;
        self.w.write_all(&header).map_err(io)?;
        self.w.flush().map_err(io)?;
        Ok(())
    }
}
