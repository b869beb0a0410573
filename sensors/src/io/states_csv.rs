//! The states CSV: one row per filter state, for plots and comparisons.
//!
//! Columns: `t, px, py, pz, vx, vy, vz, qx, qy, qz, qw, bax, bay, baz, bgx, bgy, bgz`, then
//! optionally the radar-to-IMU extrinsics `ext_tx, ext_ty, ext_tz, ext_qx, ext_qy, ext_qz, ext_qw`,
//! then one `var_<name>` column per covariance diagonal entry (variances, SI units squared;
//! orientation and extrinsic rotation errors in rad^2).

use super::error::{Location, ReadError, ReadErrorKind, WriteError};
use super::fields::{finite, time, unit_quaternion};
use crate::data::Extrinsics;
use eskf::Time;
use nalgebra::{UnitQuaternion, Vector3};
use std::fs::File;
use std::path::{Path, PathBuf};

/// One estimated state.
#[derive(Clone, Debug, PartialEq)]
pub struct StateRow {
    pub t: Time,
    /// World-frame IMU position, m.
    pub position: Vector3<f64>,
    /// World-frame IMU velocity, m/s.
    pub velocity: Vector3<f64>,
    /// R_WI.
    pub orientation: UnitQuaternion<f64>,
    pub accel_bias: Vector3<f64>,
    pub gyro_bias: Vector3<f64>,
    /// Estimated radar-to-IMU extrinsics, where the filter estimates them.
    pub extrinsics: Option<Extrinsics>,
    /// Covariance diagonal entries, in the order of the writer's `covariance_names`.
    pub covariance_diagonal: Vec<f64>,
}

const BASE: [&str; 17] =
    ["t", "px", "py", "pz", "vx", "vy", "vz", "qx", "qy", "qz", "qw", "bax", "bay", "baz", "bgx", "bgy", "bgz"];
const EXT: [&str; 7] = ["ext_tx", "ext_ty", "ext_tz", "ext_qx", "ext_qy", "ext_qz", "ext_qw"];

/// Writes a states CSV with a fixed column set chosen at creation.
pub struct StatesCsvWriter {
    path: PathBuf,
    out: csv::Writer<File>,
    with_extrinsics: bool,
    n_cov: usize,
    float: ryu::Buffer,
}

impl StatesCsvWriter {
    /// `covariance_names` become columns `var_<name>` (e.g. "px", "theta_x", "bgz").
    pub fn create(
        path: impl AsRef<Path>,
        with_extrinsics: bool,
        covariance_names: &[&str],
    ) -> Result<Self, WriteError> {
        let path = path.as_ref().to_path_buf();
        let mut out = csv::Writer::from_path(&path).map_err(|e| WriteError::new(&path, e))?;
        let mut header: Vec<String> = BASE.iter().map(|s| s.to_string()).collect();
        if with_extrinsics {
            header.extend(EXT.iter().map(|s| s.to_string()));
        }
        header.extend(covariance_names.iter().map(|n| format!("var_{n}")));
        out.write_record(&header).map_err(|e| WriteError::new(&path, e))?;
        Ok(StatesCsvWriter { path, out, with_extrinsics, n_cov: covariance_names.len(), float: ryu::Buffer::new() })
    }

    pub fn write(&mut self, r: &StateRow) -> Result<(), WriteError> {
        if r.covariance_diagonal.len() != self.n_cov {
            return Err(WriteError::invalid(
                &self.path,
                format!(
                    "row at t={} has {} covariance entries, the header has {}",
                    r.t,
                    r.covariance_diagonal.len(),
                    self.n_cov
                ),
            ));
        }
        if self.with_extrinsics != r.extrinsics.is_some() {
            return Err(WriteError::invalid(
                &self.path,
                format!("row at t={}: extrinsics presence differs from the header", r.t),
            ));
        }
        let q = r.orientation.as_ref();
        let base = r.position.iter().chain(&r.velocity).copied().chain([q.i, q.j, q.k, q.w]);
        let biases = r.accel_bias.iter().chain(&r.gyro_bias).copied();
        let extrinsics = r.extrinsics.iter().flat_map(|e| {
            let (t, eq) = (&e.translation, e.rotation.as_ref());
            [t.x, t.y, t.z, eq.i, eq.j, eq.k, eq.w]
        });
        let values = base.chain(biases).chain(extrinsics).chain(r.covariance_diagonal.iter().copied());
        self.write_row(&r.t.to_string(), values).map_err(|e| WriteError::new(&self.path, e))
    }

    /// One record, the floats in their shortest round-trip form (ryu: the writer runs once
    /// per IMU sample of a flight, and `format!` per field was most of its time).
    fn write_row(&mut self, t: &str, values: impl Iterator<Item = f64>) -> csv::Result<()> {
        self.out.write_field(t)?;
        for v in values {
            self.out.write_field(self.float.format(v))?;
        }
        self.out.write_record(None::<&[u8]>)
    }

    pub fn finish(mut self) -> Result<(), WriteError> {
        self.out.flush().map_err(|e| WriteError::new(&self.path, e))
    }
}

/// A states CSV read back: covariance names from the `var_` columns, and the rows.
#[derive(Clone, Debug, PartialEq)]
pub struct StatesCsv {
    pub covariance_names: Vec<String>,
    pub rows: Vec<StateRow>,
}

/// Reads a states CSV written by [`StatesCsvWriter`] (columns found by name).
pub fn read_states_csv(path: impl AsRef<Path>) -> Result<StatesCsv, ReadError> {
    let path = path.as_ref();
    let err = |loc, kind| ReadError::new(path, loc, kind);
    let mut rd =
        csv::ReaderBuilder::new().trim(csv::Trim::All).from_path(path).map_err(|e| err(Location::File, csv_kind(e)))?;
    let headers = rd.headers().map_err(|e| err(Location::Line(1), csv_kind(e)))?.clone();
    let find = |name: &str| {
        headers
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| err(Location::Line(1), ReadErrorKind::MissingColumn(name.into())))
    };
    let base: Vec<usize> = BASE.iter().map(|n| find(n)).collect::<Result<_, _>>()?;
    let ext: Option<Vec<usize>> = if headers.iter().any(|h| h == "ext_tx") {
        Some(EXT.iter().map(|n| find(n)).collect::<Result<_, _>>()?)
    } else {
        None
    };
    let cov: Vec<(usize, String)> =
        headers.iter().enumerate().filter_map(|(i, h)| h.strip_prefix("var_").map(|n| (i, n.to_string()))).collect();
    let mut rows = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line()).unwrap_or(0);
            err(Location::Line(line), csv_kind(e))
        })?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        let loc = || Location::Line(line);
        let get = |i: usize, name: &str| finite(name, rec.get(i).unwrap_or(""));
        let v = |idx: &[usize], names: &[&str]| -> Result<Vec<f64>, ReadErrorKind> {
            idx.iter().zip(names).map(|(&i, n)| get(i, n)).collect()
        };
        let row = (|| -> Result<StateRow, ReadErrorKind> {
            let t = time("t", rec.get(base[0]).unwrap_or(""))?;
            let b = v(&base[1..], &BASE[1..])?;
            let extrinsics = match &ext {
                Some(ix) => {
                    let e = v(ix, &EXT)?;
                    Some(Extrinsics {
                        translation: Vector3::new(e[0], e[1], e[2]),
                        rotation: unit_quaternion([e[3], e[4], e[5], e[6]])?,
                    })
                }
                None => None,
            };
            Ok(StateRow {
                t,
                position: Vector3::new(b[0], b[1], b[2]),
                velocity: Vector3::new(b[3], b[4], b[5]),
                orientation: unit_quaternion([b[6], b[7], b[8], b[9]])?,
                accel_bias: Vector3::new(b[10], b[11], b[12]),
                gyro_bias: Vector3::new(b[13], b[14], b[15]),
                extrinsics,
                covariance_diagonal: cov.iter().map(|(i, n)| get(*i, &format!("var_{n}"))).collect::<Result<_, _>>()?,
            })
        })()
        .map_err(|k| err(loc(), k))?;
        rows.push(row);
    }
    Ok(StatesCsv { covariance_names: cov.into_iter().map(|(_, n)| n).collect(), rows })
}

/// Maps a csv error to our kinds (I/O, row length, or invalid text).
pub(crate) fn csv_kind(e: csv::Error) -> ReadErrorKind {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => ReadErrorKind::Io(e),
        csv::ErrorKind::UnequalLengths { expected_len, len, .. } => {
            ReadErrorKind::RowLength { expected: expected_len as usize, found: len as usize }
        }
        csv::ErrorKind::Utf8 { err, .. } => ReadErrorKind::Invalid(format!("invalid UTF-8: {err}")),
        other => ReadErrorKind::Invalid(format!("{other:?}")),
    }
}
