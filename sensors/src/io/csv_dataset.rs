//! The dataset directory reader (imu.csv, radar.csv, optional baro.csv, groundtruth.tum and
//! calibration.toml), exactly as in dataset-format.md (version 1.1).
//!
//! Columns are found by name and unknown ones are ignored. Rows of radar.csv with the same `t`
//! (consecutive rows) form one scan. NaN or infinite values are errors naming file, line and
//! column: a text export with them is broken, unlike a driver's NaN points. So are a pressure
//! that is not positive and a baro.csv row earlier than the one before it.

use super::calibration_toml::read_calibration;
use super::error::{Location, ReadError, ReadErrorKind};
use super::fields::{finite, time};
use super::ordering::{OrderedOutput, DEFAULT_REORDER_WINDOW_NS};
use super::report::ReadReport;
use super::states_csv::csv_kind;
use super::tum::TumReader;
use crate::data::{BaroSample, Extrinsics, ImuSample, RadarPoint, RadarScan, Record};
use eskf::Time;
use nalgebra::Vector3;
use std::fs::File;
use std::path::{Path, PathBuf};

pub const IMU_FILE: &str = "imu.csv";
pub const RADAR_FILE: &str = "radar.csv";
pub const BARO_FILE: &str = "baro.csv";
pub const GROUND_TRUTH_FILE: &str = "groundtruth.tum";
pub const CALIBRATION_FILE: &str = "calibration.toml";

/// Options of [`DatasetReader`].
#[derive(Clone, Debug)]
pub struct DatasetReadOptions {
    /// Out-of-order records within this many nanoseconds are reordered; beyond it, an error.
    pub reorder_window_ns: i64,
    /// Read groundtruth.tum when present.
    pub ground_truth: bool,
}

impl Default for DatasetReadOptions {
    fn default() -> Self {
        DatasetReadOptions { reorder_window_ns: DEFAULT_REORDER_WINDOW_NS, ground_truth: true }
    }
}

/// A CSV file with named columns, read row by row.
struct Table {
    path: PathBuf,
    rd: csv::Reader<File>,
    cols: Vec<usize>,
    names: &'static [&'static str],
    optional: Vec<Option<usize>>,
    optional_names: &'static [&'static str],
    row: csv::StringRecord,
}

impl Table {
    fn open(
        path: PathBuf,
        names: &'static [&'static str],
        optional_names: &'static [&'static str],
    ) -> Result<Self, ReadError> {
        let mut rd = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(&path)
            .map_err(|e| ReadError::new(&path, Location::File, csv_kind(e)))?;
        let headers = rd.headers().map_err(|e| ReadError::new(&path, Location::Line(1), csv_kind(e)))?.clone();
        let find = |n: &str| headers.iter().position(|h| h == n);
        let mut cols = Vec::new();
        for n in names {
            cols.push(find(n).ok_or_else(|| {
                ReadError::new(&path, Location::Line(1), ReadErrorKind::MissingColumn(n.to_string()))
            })?);
        }
        let optional = optional_names.iter().map(|n| find(n)).collect();
        Ok(Table { path, rd, cols, names, optional, optional_names, row: csv::StringRecord::new() })
    }

    /// Reads the next row: its line, time and the required values (after `t`).
    fn next_row(&mut self) -> Option<Result<Row, ReadError>> {
        match self.rd.read_record(&mut self.row) {
            Ok(false) => None,
            Err(e) => {
                let line = e.position().map(|p| p.line()).unwrap_or(0);
                let loc = if line > 0 { Location::Line(line) } else { Location::File };
                Some(Err(ReadError::new(&self.path, loc, csv_kind(e))))
            }
            Ok(true) => {
                let line = self.row.position().map(|p| p.line()).unwrap_or(0);
                let r = (|| {
                    let t = time(self.names[0], &self.row[self.cols[0]])?;
                    let mut v = Vec::with_capacity(self.cols.len() - 1);
                    for (i, n) in self.cols[1..].iter().zip(&self.names[1..]) {
                        v.push(finite(n, &self.row[*i])?);
                    }
                    let mut o = Vec::with_capacity(self.optional.len());
                    for (i, n) in self.optional.iter().zip(self.optional_names) {
                        o.push(match i.map(|i| &self.row[i]) {
                            Some(text) if !text.is_empty() => Some(finite(n, text)?),
                            _ => None,
                        });
                    }
                    Ok::<_, ReadErrorKind>((t, v, o))
                })();
                Some(
                    r.map(|(t, v, o)| (line, t, v, o)).map_err(|k| ReadError::new(&self.path, Location::Line(line), k)),
                )
            }
        }
    }
}

/// baro.csv: `t,pressure`, pressure positive, rows time-ordered.
struct BaroTable {
    table: Table,
    previous: Option<Time>,
}

impl BaroTable {
    fn open(path: PathBuf) -> Result<Self, ReadError> {
        Ok(BaroTable { table: Table::open(path, &["t", "pressure"], &[])?, previous: None })
    }

    fn next_sample(&mut self) -> Head {
        let r = self.table.next_row()?;
        Some(r.and_then(|(line, t, v, _)| {
            self.check(t, v[0]).map_err(|k| ReadError::new(&self.table.path, Location::Line(line), k))?;
            self.previous = Some(t);
            Ok((Record::Baro(BaroSample { t, pressure_pa: v[0] }), Location::Line(line)))
        }))
    }

    fn check(&self, t: Time, pressure: f64) -> Result<(), ReadErrorKind> {
        if pressure <= 0.0 {
            return Err(ReadErrorKind::NonPositive { column: "pressure".into(), value: pressure });
        }
        match self.previous {
            Some(previous) if t < previous => {
                Err(ReadErrorKind::RowOutOfOrder { column: "t".into(), time: t, previous })
            }
            _ => Ok(()),
        }
    }
}

/// A row: line, time, required values after `t`, optional values.
type Row = (u64, Time, Vec<f64>, Vec<Option<f64>>);

type Head = Option<Result<(Record, Location), ReadError>>;

/// Streams the records of a dataset directory in time order.
pub struct DatasetReader {
    dir: PathBuf,
    imu: Table,
    radar: Table,
    /// The first row of the next scan, read ahead to close the current one.
    radar_pending: Option<(u64, Time, RadarPoint)>,
    gt: Option<TumReader>,
    baro: Option<BaroTable>,
    heads: [Head; 4],
    primed: bool,
    extrinsics: Option<Extrinsics>,
    out: OrderedOutput,
}

impl DatasetReader {
    pub fn open(dir: impl AsRef<Path>, opts: &DatasetReadOptions) -> Result<Self, ReadError> {
        let dir = dir.as_ref().to_path_buf();
        if !dir.is_dir() {
            return Err(ReadError::new(&dir, Location::File, ReadErrorKind::Invalid("not a dataset directory".into())));
        }
        let imu = Table::open(dir.join(IMU_FILE), &["t", "ax", "ay", "az", "wx", "wy", "wz"], &[])?;
        let radar = Table::open(dir.join(RADAR_FILE), &["t", "x", "y", "z", "doppler"], &["intensity"])?;
        let baro_path = dir.join(BARO_FILE);
        let baro = if baro_path.exists() { Some(BaroTable::open(baro_path)?) } else { None };
        let gt_path = dir.join(GROUND_TRUTH_FILE);
        let gt = if opts.ground_truth && gt_path.exists() { Some(TumReader::open(&gt_path)?) } else { None };
        let cal = dir.join(CALIBRATION_FILE);
        let extrinsics = if cal.exists() { Some(read_calibration(&cal)?) } else { None };
        Ok(DatasetReader {
            dir,
            imu,
            radar,
            radar_pending: None,
            gt,
            baro,
            heads: [None, None, None, None],
            primed: false,
            extrinsics,
            out: OrderedOutput::new(opts.reorder_window_ns),
        })
    }

    /// calibration.toml's extrinsics, where the directory has one.
    pub fn extrinsics(&self) -> Option<Extrinsics> {
        self.extrinsics
    }

    pub fn report(&self) -> &ReadReport {
        &self.out.report
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    fn next_imu(&mut self) -> Head {
        let r = self.imu.next_row()?;
        Some(r.map(|(line, t, v, _)| {
            let s = ImuSample { t, accel: Vector3::new(v[0], v[1], v[2]), gyro: Vector3::new(v[3], v[4], v[5]) };
            (Record::Imu(s), Location::Line(line))
        }))
    }

    fn radar_row(&mut self) -> Option<Result<(u64, Time, RadarPoint), ReadError>> {
        let r = self.radar.next_row()?;
        Some(r.map(|(line, t, v, o)| {
            let p = RadarPoint { position: Vector3::new(v[0], v[1], v[2]), doppler: v[3], intensity: o[0] };
            (line, t, p)
        }))
    }

    fn next_scan(&mut self) -> Head {
        let (line, t, first) = match self.radar_pending.take() {
            Some(p) => p,
            None => match self.radar_row()? {
                Ok(p) => p,
                Err(e) => return Some(Err(e)),
            },
        };
        let mut scan = RadarScan { t, points: vec![first] };
        loop {
            match self.radar_row() {
                None => break,
                Some(Err(e)) => return Some(Err(e)),
                Some(Ok((l, t2, p))) => {
                    if t2 == t {
                        scan.points.push(p);
                    } else {
                        self.radar_pending = Some((l, t2, p));
                        break;
                    }
                }
            }
        }
        Some(Ok((Record::Radar(scan), Location::Line(line))))
    }

    fn next_gt(&mut self) -> Head {
        let rd = self.gt.as_mut()?;
        let r = rd.next()?;
        let line = rd.line();
        Some(r.map(|p| (Record::GroundTruth(p), Location::Line(line))))
    }

    fn next_baro(&mut self) -> Head {
        self.baro.as_mut()?.next_sample()
    }

    fn refill(&mut self, i: usize) {
        self.heads[i] = match i {
            0 => self.next_imu(),
            1 => self.next_scan(),
            2 => self.next_gt(),
            _ => self.next_baro(),
        };
    }

    /// The source whose head is earliest (an error head first, to fail fast).
    fn pull(&mut self) -> Head {
        if !self.primed {
            self.primed = true;
            (0..self.heads.len()).for_each(|i| self.refill(i));
        }
        let mut best: Option<(usize, Time)> = None;
        for (i, h) in self.heads.iter().enumerate() {
            match h {
                Some(Err(_)) => {
                    best = Some((i, Time(i64::MIN)));
                    break;
                }
                Some(Ok((r, _))) if best.is_none_or(|(_, t)| r.time() < t) => best = Some((i, r.time())),
                _ => {}
            }
        }
        let (i, _) = best?;
        let h = self.heads[i].take();
        self.refill(i);
        h
    }
}

impl Iterator for DatasetReader {
    type Item = Result<Record, ReadError>;

    fn next(&mut self) -> Option<Self::Item> {
        let mut out = std::mem::replace(&mut self.out, OrderedOutput::new(0));
        let (imu, radar, gt) = (self.imu.path.clone(), self.radar.path.clone(), self.dir.join(GROUND_TRUTH_FILE));
        let baro = self.dir.join(BARO_FILE);
        let r = out.next_with(
            |_| self.pull(),
            |rec| match rec {
                Record::Imu(_) => imu.clone(),
                Record::Radar(_) => radar.clone(),
                Record::GroundTruth(_) => gt.clone(),
                Record::Baro(_) => baro.clone(),
            },
        );
        self.out = out;
        r
    }
}
