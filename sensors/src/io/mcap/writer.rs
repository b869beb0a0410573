//! An MCAP writer for ROS 2 recordings via the mcap crate: profile `ros2`, ros2msg schemas,
//! CDR messages, chunked (zstd) with the summary section and indexes.

use crate::data::Record;
use crate::io::error::WriteError;
use crate::io::ros::convert::RosEncoder;
use crate::io::ros::msgs::MsgKind;
use crate::io::ros::wire::Dialect;
use crate::io::ros::RosWriteOptions;
use eskf::Time;
use mcap::records::MessageHeader;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Writes records (or raw CDR messages) into an MCAP file.
pub struct McapWriter {
    path: PathBuf,
    w: mcap::Writer<BufWriter<File>>,
    enc: RosEncoder,
    schemas: HashMap<&'static str, u16>,
    channels: HashMap<String, (u16, MsgKind, u32)>,
}

impl McapWriter {
    pub fn create(path: impl AsRef<Path>, opts: &RosWriteOptions) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let f = File::create(&path).map_err(|e| WriteError::new(&path, e))?;
        let w = mcap::WriteOptions::new()
            .profile("ros2")
            .library("rio sensors")
            .create(BufWriter::new(f))
            .map_err(|e| WriteError::new(&path, e))?;
        Ok(McapWriter {
            path,
            w,
            enc: RosEncoder::new(opts, Dialect::Cdr { big_endian: false }),
            schemas: HashMap::new(),
            channels: HashMap::new(),
        })
    }

    pub fn write(&mut self, r: &Record) -> Result<(), WriteError> {
        for m in self.enc.encode(r) {
            self.write_message(&m.topic, m.kind, m.time, &m.data)?;
        }
        Ok(())
    }

    /// Writes one CDR message (with its encapsulation header).
    pub fn write_message(&mut self, topic: &str, kind: MsgKind, time: Time, data: &[u8]) -> Result<(), WriteError> {
        let p = self.path.clone();
        let err = |e| WriteError::new(&p, e);
        let (id, k, seq) = match self.channels.get(topic) {
            Some(c) => *c,
            None => {
                let schema = match self.schemas.get(kind.ros2_name()) {
                    Some(&s) => s,
                    None => {
                        let def = kind.definition(Dialect::Cdr { big_endian: false });
                        let s = self.w.add_schema(kind.ros2_name(), "ros2msg", def.as_bytes()).map_err(err)?;
                        self.schemas.insert(kind.ros2_name(), s);
                        s
                    }
                };
                let id = self.w.add_channel(schema, topic, "cdr", &BTreeMap::new()).map_err(err)?;
                (id, kind, 0)
            }
        };
        if k != kind {
            return Err(WriteError::invalid(&self.path, format!("topic {topic} already has another type")));
        }
        let ns = time.0.max(0) as u64;
        let header = MessageHeader { channel_id: id, sequence: seq, log_time: ns, publish_time: ns };
        self.w.write_to_known_channel(&header, data).map_err(err)?;
        self.channels.insert(topic.to_string(), (id, kind, seq + 1));
        Ok(())
    }

    /// Writes the summary and footer.
    pub fn finish(mut self) -> Result<(), WriteError> {
        self.w.finish().map_err(|e| WriteError::new(&self.path, e))?;
        Ok(())
    }
}
