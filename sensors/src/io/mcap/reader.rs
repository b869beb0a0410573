//! A streaming reader of ROS 2 MCAP recordings (schema encoding ros2msg, message encoding
//! cdr): the messages of one or more files, in file order, converted to records and released
//! in time order. One record or one chunk is in memory at a time (linear.rs).

use super::cdr;
use super::error::McapError;
use super::linear::Linear;
use super::records::Record as McapRecord;
use super::summary::{self, ChannelTable};
use crate::data::{Extrinsics, Record};
use crate::io::calibration_toml::read_calibration;
use crate::io::error::{Location, ReadError, ReadErrorKind};
use crate::io::ordering::OrderedOutput;
use crate::io::report::ReadReport;
use crate::io::ros::convert::{Role, RosConverter, TopicList};
use crate::io::ros::RosReadOptions;
use eskf::Time;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// What the stream keeps between records of one file.
struct State {
    table: ChannelTable,
    roles: HashMap<u16, Option<Role>>,
    conv: RosConverter,
    msg_index: u64,
}

impl State {
    /// The record of a message, if its topic is read and it converts to one.
    fn message(
        &mut self,
        lin: &Linear,
        channel: u16,
        log_time: u64,
        data: &[u8],
        report: &mut ReadReport,
    ) -> Result<Option<(Record, Location)>, ReadError> {
        let index = self.msg_index;
        self.msg_index += 1;
        let Some(c) = self.table.channels.get(&channel) else {
            return Err(lin.fail(McapError::UnknownChannel { index, channel }));
        };
        let conv = &self.conv;
        let Some(role) = *self.roles.entry(channel).or_insert_with(|| conv.role(&c.topic)) else {
            report.messages_ignored += 1;
            return Ok(None);
        };
        let time = Time(log_time.min(i64::MAX as u64) as i64);
        let loc = Location::Message { index, topic: c.topic.clone(), time };
        let res = if c.encoding != "cdr" {
            Err(ReadErrorKind::Unsupported(format!("message encoding `{}`, expected cdr", c.encoding)))
        } else {
            cdr::decoder(data).map_err(ReadErrorKind::from).and_then(|d| self.conv.convert(role, time, d, report))
        };
        match res {
            Ok(r) => Ok(r.map(|r| (r, loc))),
            Err(k) => Err(ReadError::new(&lin.path, loc, k)),
        }
    }

    /// The next record of `lin`, or `None` at the end of its data.
    fn step(&mut self, lin: &mut Linear, report: &mut ReadReport) -> Option<Result<(Record, Location), ReadError>> {
        loop {
            match lin.advance() {
                Ok(true) => {}
                Ok(false) => return None,
                Err(e) => return Some(Err(e)),
            }
            let res = match lin.record() {
                Ok(McapRecord::Message { channel_id, log_time, data }) => {
                    self.message(lin, channel_id, log_time, data, report)
                }
                Ok(r) => {
                    self.table.note(&r);
                    Ok(None)
                }
                Err(e) => Err(e),
            };
            match res {
                Ok(None) => {}
                Ok(Some(x)) => return Some(Ok(x)),
                Err(e) => return Some(Err(e)),
            }
        }
    }

    /// Per-file state: schema and channel ids are a file's own.
    fn next_file(&mut self) {
        self.table.clear();
        self.roles.clear();
        self.msg_index = 0;
    }
}

/// Reads a ROS 2 MCAP file as a time-ordered stream of records.
pub struct McapReader {
    linear: Linear,
    /// The files still to read, the next one last.
    later: Vec<PathBuf>,
    st: State,
    out: OrderedOutput,
    extrinsics: Option<Extrinsics>,
    topics: TopicList,
}

impl McapReader {
    pub fn open(path: impl AsRef<Path>, opts: &RosReadOptions) -> Result<Self, ReadError> {
        Self::open_files(vec![path.as_ref().to_path_buf()], opts)
    }

    /// Several MCAP files read one after the other as one stream (the files of a ROS 2 bag
    /// directory, in the order of its metadata.yaml). Topics are those of all files.
    pub fn open_files(files: Vec<PathBuf>, opts: &RosReadOptions) -> Result<Self, ReadError> {
        let first = files.first().cloned().ok_or_else(|| {
            ReadError::new(".", Location::File, ReadErrorKind::Invalid("no MCAP file to read".into()))
        })?;
        let mut topics = TopicList::new();
        for path in &files {
            let channels = summary::channels(path)?;
            topics.extend(channels.into_values().map(|c| (c.topic, c.schema)));
        }
        topics.sort();
        topics.dedup();
        let conv = RosConverter::new(&topics, opts).map_err(|k| ReadError::new(&first, Location::File, k))?;
        let extrinsics = opts.calibration.as_ref().map(read_calibration).transpose()?;
        let out = OrderedOutput::new(conv.reorder_window_ns());
        Ok(McapReader {
            linear: Linear::open(&first)?,
            later: files.into_iter().skip(1).rev().collect(),
            st: State { table: ChannelTable::default(), roles: HashMap::new(), conv, msg_index: 0 },
            out,
            extrinsics,
            topics,
        })
    }

    pub fn topics(&self) -> &TopicList {
        &self.topics
    }

    /// The topics chosen: (IMU, radar, ground truth, trigger).
    pub fn selected_topics(&self) -> (&str, &str, Option<&str>, Option<&str>) {
        let c = &self.st.conv;
        (&c.imu_topic, &c.radar_topic, c.ground_truth_topic.as_deref(), c.trigger_topic.as_deref())
    }

    /// The sensor_msgs/FluidPressure topic read, if any.
    pub fn baro_topic(&self) -> Option<&str> {
        self.st.conv.baro_topic.as_deref()
    }

    pub fn extrinsics(&self) -> Option<Extrinsics> {
        self.extrinsics
    }

    pub fn report(&self) -> &ReadReport {
        &self.out.report
    }
}

impl Iterator for McapReader {
    type Item = Result<Record, ReadError>;
    fn next(&mut self) -> Option<Self::Item> {
        let current = std::cell::RefCell::new(self.linear.path.clone());
        let (linear, later, st) = (&mut self.linear, &mut self.later, &mut self.st);
        let source = |rep: &mut ReadReport| loop {
            if let Some(r) = st.step(linear, rep) {
                *current.borrow_mut() = linear.path.clone();
                return Some(r);
            }
            let path = later.pop()?;
            match Linear::open(&path) {
                Ok(l) => *linear = l,
                Err(e) => return Some(Err(e)),
            }
            st.next_file();
        };
        self.out.next_with(source, |_| current.borrow().clone())
    }
}
