//! A streaming ROS 1 bag (v2.0) reader: one chunk in memory at a time, so bags of any size work.
//!
//! Topics are found from the connection records of the index section (at `index_pos`); a bag
//! without one (e.g. a recording that was killed) is scanned once for them first.

use super::error::BagRecordError;
use super::records::*;
use crate::data::{Extrinsics, Record};
use crate::io::calibration_toml::read_calibration;
use crate::io::error::{Location, ReadError, ReadErrorKind};
use crate::io::ordering::OrderedOutput;
use crate::io::report::ReadReport;
use crate::io::ros::convert::{Role, RosConverter, TopicList};
use crate::io::ros::wire::{Decoder, Dialect};
use crate::io::ros::RosReadOptions;
use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// Uncompressed chunks larger than this are taken as corruption (rosbag's default is 768 KiB).
const MAX_CHUNK: u64 = 1 << 30;

struct Raw {
    header: Vec<u8>,
    data: Vec<u8>,
}

/// Record-level access to the file.
struct BagFile {
    path: PathBuf,
    rd: BufReader<File>,
    len: u64,
    pos: u64,
}

impl BagFile {
    fn err(&self, at: u64, kind: ReadErrorKind) -> ReadError {
        ReadError::new(&self.path, Location::Byte(at), kind)
    }

    fn read_u32(&mut self, what: &str) -> Result<u32, ReadError> {
        let at = self.pos;
        let mut b = [0u8; 4];
        self.rd.read_exact(&mut b).map_err(|_| {
            self.err(at, ReadErrorKind::Truncated(format!("{what} length cut short (file is {} bytes)", self.len)))
        })?;
        self.pos += 4;
        Ok(u32::from_le_bytes(b))
    }

    fn read_bytes(&mut self, n: u32, what: &str, limit: u64) -> Result<Vec<u8>, ReadError> {
        let at = self.pos;
        if n as u64 > self.len.saturating_sub(self.pos) {
            return Err(self.err(
                at,
                ReadErrorKind::Truncated(format!(
                    "{what} of {n} bytes runs past the end of the file ({} bytes)",
                    self.len
                )),
            ));
        }
        if n as u64 > limit {
            return Err(self.err(at, ReadErrorKind::Corrupt(format!("{what} of {n} bytes is implausibly large"))));
        }
        let mut v = vec![0u8; n as usize];
        self.rd.read_exact(&mut v).map_err(|e| self.err(at, e.into()))?;
        self.pos += n as u64;
        Ok(v)
    }

    /// The next top-level record with its offset, or `None` at the end of the file.
    fn next_record(&mut self) -> Result<Option<(u64, Raw)>, ReadError> {
        if self.pos >= self.len {
            return Ok(None);
        }
        let at = self.pos;
        let hl = self.read_u32("record header")?;
        let header = self.read_bytes(hl, "record header", MAX_HEADER_LEN as u64)?;
        let dl = self.read_u32("record data")?;
        let data = self.read_bytes(dl, "record data", MAX_CHUNK)?;
        Ok(Some((at, Raw { header, data })))
    }

    fn seek(&mut self, to: u64) -> Result<(), ReadError> {
        self.rd.seek(SeekFrom::Start(to)).map_err(|e| self.err(to, e.into()))?;
        self.pos = to;
        Ok(())
    }
}

fn fields(h: &[u8], path: &Path, at: u64) -> Result<Fields, ReadError> {
    Fields::parse(h).map_err(|e| corrupt(path, at, e))
}

/// A record at byte `at` of `path` that does not parse.
fn corrupt(path: &Path, at: u64, e: BagRecordError) -> ReadError {
    ReadError::new(path, Location::Byte(at), e.into())
}

/// (conn id, topic, type) of a connection record.
fn connection(f: &Fields, data: &[u8]) -> Result<(u32, String, String), BagRecordError> {
    let conn = f.u32("conn")?;
    let topic = f.string("topic")?;
    let ty = Fields::parse(data)?.string("type")?;
    Ok((conn, topic, ty))
}

/// A chunk's records. lz4 is the LZ4 frame format (roslz4 writes standard frames), bz2 is
/// bzip2; both decoders are pure Rust. Output stops one byte past `size`, so a corrupt chunk
/// cannot make the reader allocate more than its header says.
fn decompress(compression: &str, data: &[u8], size: u32) -> Result<Vec<u8>, BagRecordError> {
    let mut out = Vec::with_capacity(size as usize);
    let limit = size as u64 + 1;
    match compression {
        "none" => out.extend_from_slice(data),
        "lz4" => {
            lz4_flex::frame::FrameDecoder::new(data)
                .take(limit)
                .read_to_end(&mut out)
                .map_err(|source| BagRecordError::Decompress { compression: "lz4", source })?;
        }
        "bz2" => {
            bzip2::read::BzDecoder::new(data)
                .take(limit)
                .read_to_end(&mut out)
                .map_err(|source| BagRecordError::Decompress { compression: "bz2", source })?;
        }
        other => return Err(BagRecordError::UnsupportedCompression { compression: other.into() }),
    }
    if out.len() != size as usize {
        return Err(BagRecordError::ChunkSize { actual: out.len(), expected: size });
    }
    Ok(out)
}

/// The message stream (before ordering).
struct BagStream {
    file: BagFile,
    conns: HashMap<u32, (String, Option<Role>)>,
    conv: RosConverter,
    chunk: Vec<u8>,
    chunk_pos: usize,
    chunk_at: u64,
    msg_index: u64,
}

impl BagStream {
    fn register(&mut self, conn: u32, topic: String) {
        let role = self.conv.role(&topic);
        self.conns.entry(conn).or_insert((topic, role));
    }

    fn message(
        &mut self,
        f: &Fields,
        data: &[u8],
        at: u64,
        report: &mut ReadReport,
    ) -> Result<Option<(Record, Location)>, ReadError> {
        let path = self.file.path.clone();
        let corrupt = |e: BagRecordError| corrupt(&path, at, e);
        let conn = f.u32("conn").map_err(corrupt)?;
        let time = f.time("time").map_err(corrupt)?;
        let index = self.msg_index;
        self.msg_index += 1;
        let (topic, role) = self.conns.get(&conn).ok_or_else(|| corrupt(BagRecordError::UnknownConnection { conn }))?;
        let loc = Location::Message { index, topic: topic.clone(), time };
        let Some(role) = *role else {
            report.messages_ignored += 1;
            return Ok(None);
        };
        match self.conv.convert(role, time, Decoder::new(data, 0, Dialect::Ros1), report) {
            Ok(Some(r)) => Ok(Some((r, loc))),
            Ok(None) => Ok(None),
            Err(kind) => Err(ReadError::new(&path, loc, kind)),
        }
    }

    fn step(&mut self, report: &mut ReadReport) -> Option<Result<(Record, Location), ReadError>> {
        loop {
            let r = if self.chunk_pos < self.chunk.len() { self.chunk_step(report) } else { self.file_step(report) };
            match r {
                Ok(Step::Record(rec, loc)) => return Some(Ok((rec, loc))),
                Ok(Step::Continue) => {}
                Ok(Step::End) => return None,
                Err(e) => return Some(Err(e)),
            }
        }
    }

    fn chunk_step(&mut self, report: &mut ReadReport) -> Result<Step, ReadError> {
        let at = self.chunk_at;
        let chunk = std::mem::take(&mut self.chunk);
        let res = (|| {
            let (h, d, n) = split_record(&chunk[self.chunk_pos..])
                .map_err(|e| corrupt(&self.file.path, at, BagRecordError::InChunk(Box::new(e))))?;
            self.chunk_pos += n;
            let f = fields(h, &self.file.path, at)?;
            self.inner_record(&f, d, at, report)
        })();
        self.chunk = chunk;
        res
    }

    fn inner_record(&mut self, f: &Fields, d: &[u8], at: u64, report: &mut ReadReport) -> Result<Step, ReadError> {
        let path = self.file.path.clone();
        let corrupt = |e: BagRecordError| corrupt(&path, at, e);
        match f.op().map_err(corrupt)? {
            OP_MSG_DATA => Ok(match self.message(f, d, at, report)? {
                Some((r, l)) => Step::Record(r, l),
                None => Step::Continue,
            }),
            OP_CONNECTION => {
                let (c, t, _) = connection(f, d).map_err(corrupt)?;
                self.register(c, t);
                Ok(Step::Continue)
            }
            _ => Ok(Step::Continue),
        }
    }

    fn file_step(&mut self, report: &mut ReadReport) -> Result<Step, ReadError> {
        let Some((at, raw)) = self.file.next_record()? else { return Ok(Step::End) };
        let path = self.file.path.clone();
        let f = fields(&raw.header, &path, at)?;
        let corrupt = |e: BagRecordError| corrupt(&path, at, e);
        if f.op().map_err(corrupt)? == OP_CHUNK {
            let comp = f.string("compression").map_err(corrupt)?;
            let size = f.u32("size").map_err(corrupt)?;
            if size as u64 > MAX_CHUNK {
                return Err(corrupt(BagRecordError::ChunkTooLarge { size }));
            }
            self.chunk = decompress(&comp, &raw.data, size).map_err(corrupt)?;
            self.chunk_pos = 0;
            self.chunk_at = at;
            return Ok(Step::Continue);
        }
        self.inner_record(&f, &raw.data, at, report)
    }
}

enum Step {
    Record(Record, Location),
    Continue,
    End,
}

/// Reads a ROS 1 bag as a time-ordered stream of records.
pub struct Ros1BagReader {
    stream: BagStream,
    out: OrderedOutput,
    extrinsics: Option<Extrinsics>,
    topics: TopicList,
}

impl Ros1BagReader {
    pub fn open(path: impl AsRef<Path>, opts: &RosReadOptions) -> Result<Self, ReadError> {
        let path = path.as_ref().to_path_buf();
        let f = File::open(&path).map_err(|e| ReadError::io(&path, e))?;
        let len = f.metadata().map_err(|e| ReadError::io(&path, e))?.len();
        let mut file = BagFile { path: path.clone(), rd: BufReader::with_capacity(1 << 20, f), len, pos: 0 };
        let mut magic = [0u8; 13];
        if file.rd.read_exact(&mut magic).is_err() || magic != MAGIC {
            return Err(file.err(0, ReadErrorKind::Corrupt("not a ROS bag v2.0 (bad magic line)".into())));
        }
        file.pos = 13;
        let (at, raw) =
            file.next_record()?.ok_or_else(|| file.err(13, ReadErrorKind::Truncated("no bag header record".into())))?;
        let f = fields(&raw.header, &path, at)?;
        let corrupt = |e: BagRecordError| corrupt(&path, at, e);
        if f.op().map_err(corrupt)? != OP_BAG_HEADER {
            return Err(corrupt(BagRecordError::NotBagHeader));
        }
        let index_pos = f.u64("index_pos").map_err(corrupt)?;
        let data_start = file.pos;

        let topics = Self::discover(&mut file, index_pos, data_start)?;
        file.seek(data_start)?;
        let topic_list: TopicList = {
            let mut v: TopicList = topics.values().cloned().collect();
            v.sort();
            v.dedup();
            v
        };
        let conv = RosConverter::new(&topic_list, opts).map_err(|k| ReadError::new(&path, Location::File, k))?;
        let mut stream =
            BagStream { file, conns: HashMap::new(), conv, chunk: Vec::new(), chunk_pos: 0, chunk_at: 0, msg_index: 0 };
        for (c, (t, _)) in topics {
            stream.register(c, t);
        }
        let extrinsics = opts.calibration.as_ref().map(read_calibration).transpose()?;
        let out = OrderedOutput::new(stream.conv.reorder_window_ns());
        Ok(Ros1BagReader { stream, out, extrinsics, topics: topic_list })
    }

    /// Connections from the index section, or from a scan of the whole bag if it has none.
    fn discover(
        file: &mut BagFile,
        index_pos: u64,
        data_start: u64,
    ) -> Result<HashMap<u32, (String, String)>, ReadError> {
        let mut conns = HashMap::new();
        let indexed = index_pos >= data_start && index_pos < file.len;
        file.seek(if indexed { index_pos } else { data_start })?;
        while let Some((at, raw)) = file.next_record()? {
            let f = fields(&raw.header, &file.path, at)?;
            let corrupt = |e: BagRecordError| corrupt(&file.path, at, e);
            match f.op().map_err(corrupt)? {
                OP_CONNECTION => {
                    let (c, t, ty) = connection(&f, &raw.data).map_err(corrupt)?;
                    conns.insert(c, (t, ty));
                }
                OP_CHUNK if !indexed => {
                    let comp = f.string("compression").map_err(corrupt)?;
                    let size = f.u32("size").map_err(corrupt)?;
                    let chunk = decompress(&comp, &raw.data, size).map_err(corrupt)?;
                    let mut p = 0;
                    while p < chunk.len() {
                        let (h, d, n) = split_record(&chunk[p..]).map_err(corrupt)?;
                        p += n;
                        let f = Fields::parse(h).map_err(corrupt)?;
                        if f.op().map_err(corrupt)? == OP_CONNECTION {
                            let (c, t, ty) = connection(&f, d).map_err(corrupt)?;
                            conns.insert(c, (t, ty));
                        }
                    }
                }
                _ => {}
            }
        }
        Ok(conns)
    }

    /// The topics and types in the bag.
    pub fn topics(&self) -> &TopicList {
        &self.topics
    }

    /// The topics chosen: (IMU, radar, ground truth, trigger).
    pub fn selected_topics(&self) -> (&str, &str, Option<&str>, Option<&str>) {
        let c = &self.stream.conv;
        (&c.imu_topic, &c.radar_topic, c.ground_truth_topic.as_deref(), c.trigger_topic.as_deref())
    }

    /// The sensor_msgs/FluidPressure topic read, if any.
    pub fn baro_topic(&self) -> Option<&str> {
        self.stream.conv.baro_topic.as_deref()
    }

    /// The extrinsics of `RosReadOptions::calibration`, if given.
    pub fn extrinsics(&self) -> Option<Extrinsics> {
        self.extrinsics
    }

    pub fn report(&self) -> &ReadReport {
        &self.out.report
    }
}

impl Iterator for Ros1BagReader {
    type Item = Result<Record, ReadError>;
    fn next(&mut self) -> Option<Self::Item> {
        let path = self.stream.file.path.clone();
        let stream = &mut self.stream;
        self.out.next_with(|rep| stream.step(rep), |_| path.clone())
    }
}
