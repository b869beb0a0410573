//! The time-ordering policy shared by every reader.
//!
//! Records are held in a small buffer and released in time order once they are older than the
//! newest seen record by more than the reorder window (default 0.1 s). A record that arrives
//! later than that, i.e. older than something already released, is an error: the stream cannot
//! be put right without unbounded buffering. A record with exactly the time of the previous
//! released record of its stream is a duplicate and is dropped (counted and warned).
//! Ties between streams release IMU first, then radar, then ground truth, then barometer, so the
//! same content read from different containers gives the same stream.

use super::error::ReadErrorKind;
use super::report::{ReadReport, Warning};
use crate::data::Record;
use eskf::Time;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Default reorder window: 0.1 s.
pub const DEFAULT_REORDER_WINDOW_NS: i64 = 100_000_000;

fn rank(r: &Record) -> u8 {
    match r {
        Record::Imu(_) => 0,
        Record::Radar(_) => 1,
        Record::GroundTruth(_) => 2,
        Record::Baro(_) => 3,
    }
}

pub(crate) fn stream_name(r: &Record) -> &'static str {
    match r {
        Record::Imu(_) => "IMU",
        Record::Radar(_) => "radar",
        Record::GroundTruth(_) => "ground-truth",
        Record::Baro(_) => "barometer",
    }
}

struct Entry {
    key: (Time, u8, u64),
    record: Record,
}

impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.key.cmp(&o.key)
    }
}

/// A bounded reorder buffer.
pub struct Reorderer {
    window_ns: i64,
    heap: BinaryHeap<Reverse<Entry>>,
    seq: u64,
    newest: Option<Time>,
    last_released: Option<Time>,
    last_per_stream: [Option<Time>; 4],
}

impl Reorderer {
    pub fn new(window_ns: i64) -> Self {
        Reorderer {
            window_ns: window_ns.max(0),
            heap: BinaryHeap::new(),
            seq: 0,
            newest: None,
            last_released: None,
            last_per_stream: [None; 4],
        }
    }

    /// Adds a record; an error if it is older than something already released.
    pub fn push(&mut self, record: Record, report: &mut ReadReport) -> Result<(), ReadErrorKind> {
        let t = record.time();
        if let Some(last) = self.last_released {
            if t < last {
                return Err(ReadErrorKind::OutOfOrder {
                    stream: stream_name(&record),
                    time: t,
                    late_s: last.seconds_since(t),
                    window_s: self.window_ns as f64 * 1e-9,
                });
            }
        }
        match self.newest {
            Some(n) if t < n => {
                report.reordered += 1;
                report.warn(Warning::Reordered { stream: stream_name(&record), time: t, late_s: n.seconds_since(t) });
            }
            _ => self.newest = Some(t),
        }
        self.seq += 1;
        self.heap.push(Reverse(Entry { key: (t, rank(&record), self.seq), record }));
        Ok(())
    }

    /// The next record that can no longer be preceded by a later arrival; `flush` releases all.
    pub fn pop(&mut self, flush: bool, report: &mut ReadReport) -> Option<Record> {
        loop {
            let head_t = self.heap.peek()?.0.key.0;
            let newest = self.newest.unwrap_or(head_t);
            if !flush && newest.0.saturating_sub(head_t.0) <= self.window_ns {
                return None;
            }
            let Reverse(e) = self.heap.pop()?;
            let r = e.record;
            let slot = &mut self.last_per_stream[rank(&r) as usize];
            if *slot == Some(head_t) {
                report.duplicates_dropped += 1;
                report.warn(Warning::DuplicateDropped { stream: stream_name(&r), time: head_t });
                continue;
            }
            *slot = Some(head_t);
            self.last_released = Some(head_t);
            match &r {
                Record::Imu(_) => report.imu_samples += 1,
                Record::Radar(s) => {
                    report.radar_scans += 1;
                    report.radar_points += s.points.len() as u64;
                }
                Record::GroundTruth(_) => report.ground_truth_poses += 1,
                Record::Baro(_) => report.baro_samples += 1,
            }
            return Some(r);
        }
    }

    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }
}

/// The reorder buffer plus the unit checks and the report: the common tail of every reader.
pub(crate) struct OrderedOutput {
    reorder: Reorderer,
    units: super::units::UnitCheck,
    pub report: ReadReport,
    exhausted: bool,
    failed: bool,
}

impl OrderedOutput {
    pub fn new(window_ns: i64) -> Self {
        OrderedOutput {
            reorder: Reorderer::new(window_ns),
            units: Default::default(),
            report: ReadReport::default(),
            exhausted: false,
            failed: false,
        }
    }

    /// Drives a reader: pulls from `source` until a record can be released.
    /// `source` yields records with the location to name if they break the ordering policy.
    /// `path_of` names the file of a record that breaks the ordering policy.
    pub fn next_with<F, P>(&mut self, mut source: F, path_of: P) -> Option<Result<Record, super::ReadError>>
    where
        F: FnMut(&mut ReadReport) -> Option<Result<(Record, super::Location), super::ReadError>>,
        P: Fn(&Record) -> std::path::PathBuf,
    {
        if self.failed {
            return None;
        }
        loop {
            if let Some(r) = self.reorder.pop(self.exhausted, &mut self.report) {
                if let Record::Imu(s) = &r {
                    self.units.observe(s, &mut self.report);
                }
                return Some(Ok(r));
            }
            if self.exhausted {
                self.units.finish(&mut self.report);
                return None;
            }
            match source(&mut self.report) {
                Some(Ok((rec, loc))) => {
                    let path = path_of(&rec);
                    if let Err(kind) = self.reorder.push(rec, &mut self.report) {
                        self.failed = true;
                        return Some(Err(super::ReadError::new(path, loc, kind)));
                    }
                }
                Some(Err(e)) => {
                    self.failed = true;
                    return Some(Err(e));
                }
                None => self.exhausted = true,
            }
        }
    }
}
