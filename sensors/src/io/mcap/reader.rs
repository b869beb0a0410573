//! A streaming MCAP reader for ROS 2 recordings (schema encoding ros2msg, message encoding
//! cdr), built on the mcap crate's sans-io linear reader: it holds one record (or chunk)
//! at a time, so files of any size work. Chunks may be zstd or lz4 compressed.

use super::cdr;
use crate::data::{Extrinsics, Record};
use crate::io::calibration_toml::read_calibration;
use crate::io::error::{Location, ReadError, ReadErrorKind};
use crate::io::ordering::OrderedOutput;
use crate::io::report::ReadReport;
use crate::io::ros::convert::{Role, RosConverter, TopicList};
use crate::io::ros::RosReadOptions;
use eskf::Time;
use mcap::records::Record as McapRecord;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
/// Records (after decompression) larger than this are taken as corruption.
const RECORD_LIMIT: usize = 1 << 30;

/// channel id -> (topic, schema name, message encoding).
type Channels = HashMap<u16, (String, String, String)>;

struct Linear {
    path: PathBuf,
    file: BufReader<File>,
    reader: LinearReader,
    read: u64,
}

impl Linear {
    fn new(path: &Path) -> Result<Self, ReadError> {
        let f = File::open(path).map_err(|e| ReadError::io(path, e))?;
        Ok(Linear {
            path: path.to_path_buf(),
            file: BufReader::with_capacity(1 << 20, f),
            reader: LinearReader::new_with_options(
                LinearReaderOptions::default().with_record_length_limit(RECORD_LIMIT),
            ),
            read: 0,
        })
    }

    /// Feeds the reader until it yields a record; `f` sees (opcode, body).
    fn next<T>(&mut self, mut f: impl FnMut(u8, &[u8]) -> T) -> Option<Result<T, ReadError>> {
        loop {
            let ev = match self.reader.next_event()? {
                Ok(ev) => ev,
                Err(e) => {
                    let kind = match e {
                        mcap::McapError::UnexpectedEof => ReadErrorKind::Truncated(e.to_string()),
                        e => ReadErrorKind::Corrupt(e.to_string()),
                    };
                    let at = self.read;
                    return Some(Err(ReadError::new(&self.path, Location::Byte(at), kind)));
                }
            };
            match ev {
                LinearReadEvent::ReadRequest(n) => {
                    let buf = self.reader.insert(n);
                    let mut got = 0;
                    while got < n {
                        match self.file.read(&mut buf[got..]) {
                            Ok(0) => break,
                            Ok(k) => got += k,
                            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                            Err(e) => {
                                return Some(Err(ReadError::new(&self.path, Location::Byte(self.read), e.into())))
                            }
                        }
                    }
                    self.reader.notify_read(got);
                    self.read += got as u64;
                }
                LinearReadEvent::Record { opcode, data } => return Some(Ok(f(opcode, data))),
            }
        }
    }
}

fn note(schemas: &mut HashMap<u16, String>, channels: &mut Channels, r: &McapRecord) {
    match r {
        McapRecord::Schema { header, .. } => {
            schemas.insert(header.id, header.name.clone());
        }
        McapRecord::Channel(c) => {
            let ty = schemas.get(&c.schema_id).cloned().unwrap_or_default();
            channels.insert(c.id, (c.topic.clone(), ty, c.message_encoding.clone()));
        }
        _ => {}
    }
}

/// Schemas and channels from the summary section, if the file has one.
fn summary_channels(path: &Path) -> Option<Channels> {
    let mut f = File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    const FOOTER: u64 = 1 + 8 + 20 + 8;
    if len < 8 + FOOTER {
        return None;
    }
    f.seek(SeekFrom::Start(len - FOOTER)).ok()?;
    let mut tail = [0u8; FOOTER as usize];
    f.read_exact(&mut tail).ok()?;
    if tail[0] != 0x02 || &tail[29..] != MAGIC {
        return None;
    }
    let start = u64::from_le_bytes(tail[9..17].try_into().ok()?);
    let end = len - FOOTER;
    if start == 0 || start >= end || end - start > RECORD_LIMIT as u64 {
        return None;
    }
    f.seek(SeekFrom::Start(start)).ok()?;
    let mut buf = vec![0u8; (end - start) as usize];
    f.read_exact(&mut buf).ok()?;
    let (mut schemas, mut channels) = (HashMap::new(), Channels::new());
    let mut p = 0usize;
    while p + 9 <= buf.len() {
        let op = buf[p];
        let n = u64::from_le_bytes(buf[p + 1..p + 9].try_into().ok()?) as usize;
        let body = buf.get(p + 9..(p + 9).checked_add(n)?)?;
        if let Ok(r) = mcap::parse_record(op, body) {
            note(&mut schemas, &mut channels, &r);
        }
        p += 9 + n;
    }
    (!channels.is_empty()).then_some(channels)
}

/// What the stream keeps between records.
struct State {
    schemas: HashMap<u16, String>,
    channels: Channels,
    roles: HashMap<u16, Option<Role>>,
    conv: RosConverter,
    msg_index: u64,
}

/// A failure, with its location when it is a message's (else the byte offset is used).
type Failure = (Option<Location>, ReadErrorKind);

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
            let channels = match summary_channels(path) {
                Some(c) => c,
                None => Self::scan_channels(path)?,
            };
            topics.extend(channels.values().map(|(t, ty, _)| (t.clone(), ty.clone())));
        }
        topics.sort();
        topics.dedup();
        let conv = RosConverter::new(&topics, opts).map_err(|k| ReadError::new(&first, Location::File, k))?;
        let extrinsics = opts.calibration.as_ref().map(read_calibration).transpose()?;
        let out = OrderedOutput::new(conv.reorder_window_ns());
        Ok(McapReader {
            linear: Linear::new(&first)?,
            later: files.into_iter().skip(1).rev().collect(),
            st: State { schemas: HashMap::new(), channels: Channels::new(), roles: HashMap::new(), conv, msg_index: 0 },
            out,
            extrinsics,
            topics,
        })
    }

    /// A pass over the whole file for its channels, when it has no summary section.
    fn scan_channels(path: &Path) -> Result<Channels, ReadError> {
        let mut lin = Linear::new(path)?;
        let (mut schemas, mut channels) = (HashMap::new(), Channels::new());
        while let Some(r) = lin.next(|op, body| {
            if let Ok(r) = mcap::parse_record(op, body) {
                note(&mut schemas, &mut channels, &r);
            }
        }) {
            r?;
        }
        Ok(channels)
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

    fn step(
        linear: &mut Linear,
        st: &mut State,
        report: &mut ReadReport,
    ) -> Option<Result<(Record, Location), ReadError>> {
        let path = linear.path.clone();
        loop {
            let State { schemas, channels, roles, conv, msg_index: index } = &mut *st;
            let r = linear.next(|op, body| -> Result<Option<(Record, Location)>, Failure> {
                let rec = mcap::parse_record(op, body).map_err(|e| (None, ReadErrorKind::Corrupt(e.to_string())))?;
                if let McapRecord::Message { header, data } = &rec {
                    let i = *index;
                    *index += 1;
                    let time = Time(header.log_time.min(i64::MAX as u64) as i64);
                    let (topic, _, enc) = channels.get(&header.channel_id).ok_or_else(|| {
                        (None, ReadErrorKind::Corrupt(format!("message {i} on unknown channel {}", header.channel_id)))
                    })?;
                    let role = *roles.entry(header.channel_id).or_insert_with(|| conv.role(topic));
                    let Some(role) = role else {
                        report.messages_ignored += 1;
                        return Ok(None);
                    };
                    let loc = Location::Message { index: i, topic: topic.clone(), time };
                    let res = (|| {
                        if enc != "cdr" {
                            return Err(ReadErrorKind::Unsupported(format!("message encoding `{enc}`, expected cdr")));
                        }
                        let d = cdr::decoder(data)?;
                        conv.convert(role, time, d, report)
                    })();
                    return match res {
                        Ok(Some(r)) => Ok(Some((r, loc))),
                        Ok(None) => Ok(None),
                        Err(k) => Err((Some(loc), k)),
                    };
                }
                note(schemas, channels, &rec);
                Ok(None)
            })?;
            match r {
                Err(e) => return Some(Err(e)),
                Ok(Ok(Some(x))) => return Some(Ok(x)),
                Ok(Ok(None)) => {}
                Ok(Err((loc, k))) => {
                    let loc = loc.unwrap_or(Location::Byte(linear.read));
                    return Some(Err(ReadError::new(&path, loc, k)));
                }
            }
        }
    }
}

/// The next file's reader, with the per-file state (schema and channel ids) reset.
fn next_file(linear: &mut Linear, later: &mut Vec<PathBuf>, st: &mut State) -> Option<Result<(), ReadError>> {
    let path = later.pop()?;
    Some(Linear::new(&path).map(|l| {
        *linear = l;
        st.schemas.clear();
        st.channels.clear();
        st.roles.clear();
        st.msg_index = 0;
    }))
}

impl Iterator for McapReader {
    type Item = Result<Record, ReadError>;
    fn next(&mut self) -> Option<Self::Item> {
        let current = std::cell::RefCell::new(self.linear.path.clone());
        let (linear, later, st) = (&mut self.linear, &mut self.later, &mut self.st);
        let source = |rep: &mut ReadReport| loop {
            let r = Self::step(linear, st, rep);
            if r.is_some() {
                *current.borrow_mut() = linear.path.clone();
                return r;
            }
            if let Err(e) = next_file(linear, later, st)? {
                return Some(Err(e));
            }
        };
        self.out.next_with(source, |_| current.borrow().clone())
    }
}
