//! TUM trajectories: `t x y z qx qy qz qw` per line, space separated, `#` comments.

use super::error::{Location, ReadError, ReadErrorKind, WriteError};
use super::fields::{finite, time, unit_quaternion};
use crate::data::StampedPose;
use nalgebra::Vector3;
use std::fs::File;
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

const COLUMNS: [&str; 8] = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"];

/// Parses one non-comment TUM line.
pub fn parse_tum_line(line: &str) -> Result<StampedPose, ReadErrorKind> {
    let parts: Vec<&str> = line.split_whitespace().collect();
    if parts.len() != 8 {
        return Err(ReadErrorKind::RowLength { expected: 8, found: parts.len() });
    }
    let t = time("t", parts[0])?;
    let mut v = [0.0; 7];
    for i in 0..7 {
        v[i] = finite(COLUMNS[i + 1], parts[i + 1])?;
    }
    Ok(StampedPose {
        t,
        position: Vector3::new(v[0], v[1], v[2]),
        orientation: unit_quaternion([v[3], v[4], v[5], v[6]])?,
    })
}

/// Streams poses from a TUM file, in file order.
pub struct TumReader {
    path: PathBuf,
    lines: std::io::Lines<BufReader<File>>,
    line_no: u64,
    failed: bool,
}

impl TumReader {
    pub fn open(path: impl AsRef<Path>) -> Result<Self, ReadError> {
        let path = path.as_ref().to_path_buf();
        let f = File::open(&path).map_err(|e| ReadError::io(&path, e))?;
        Ok(TumReader { path, lines: BufReader::new(f).lines(), line_no: 0, failed: false })
    }

    /// The line of the pose returned last.
    pub fn line(&self) -> u64 {
        self.line_no
    }
}

impl Iterator for TumReader {
    type Item = Result<StampedPose, ReadError>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.failed {
            return None;
        }
        loop {
            let line = self.lines.next()?;
            self.line_no += 1;
            let loc = Location::Line(self.line_no);
            let line = match line {
                Ok(l) => l,
                Err(e) => {
                    self.failed = true;
                    return Some(Err(ReadError::new(&self.path, loc, e.into())));
                }
            };
            let s = line.trim();
            if s.is_empty() || s.starts_with('#') {
                continue;
            }
            let r = parse_tum_line(s).map_err(|k| ReadError::new(&self.path, loc, k));
            self.failed = r.is_err();
            return Some(r);
        }
    }
}

/// Reads a whole TUM file.
pub fn read_tum(path: impl AsRef<Path>) -> Result<Vec<StampedPose>, ReadError> {
    TumReader::open(path)?.collect()
}

/// Writes TUM lines; times with nine exact decimals, values in shortest round-trip form.
pub struct TumWriter {
    path: PathBuf,
    out: BufWriter<File>,
    /// Shortest round-trip floats, without a `format!` per field.
    float: ryu::Buffer,
}

impl TumWriter {
    pub fn create(path: impl AsRef<Path>) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let f = File::create(&path).map_err(|e| WriteError::new(&path, e))?;
        let mut w = TumWriter { path, out: BufWriter::new(f), float: ryu::Buffer::new() };
        w.out
            .write_all(b"# t x y z qx qy qz qw (pose of the IMU frame in the world frame)\n")
            .map_err(|e| WriteError::new(&w.path, e))?;
        Ok(w)
    }

    pub fn write(&mut self, p: &StampedPose) -> Result<(), WriteError> {
        let q = p.orientation.as_ref();
        let mut line = p.t.to_string();
        for v in [p.position.x, p.position.y, p.position.z, q.i, q.j, q.k, q.w] {
            line.push(' ');
            line.push_str(self.float.format(v));
        }
        line.push('\n');
        self.out.write_all(line.as_bytes()).map_err(|e| WriteError::new(&self.path, e))
    }

    pub fn finish(mut self) -> Result<(), WriteError> {
        self.out.flush().map_err(|e| WriteError::new(&self.path, e))
    }
}

/// Writes a whole trajectory as a TUM file.
pub fn write_tum(path: impl AsRef<Path>, poses: &[StampedPose]) -> Result<(), WriteError> {
    let mut w = TumWriter::create(path)?;
    for p in poses {
        w.write(p)?;
    }
    w.finish()
}
