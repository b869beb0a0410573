//! calibration.toml: the radar-to-IMU extrinsics (see dataset-format.md).

use super::error::{Location, ReadError, ReadErrorKind, WriteError};
use super::fields::unit_quaternion;
use crate::data::Extrinsics;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Serialize, Deserialize)]
struct CalibrationFile {
    radar_in_imu: RadarInImu,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RadarInImu {
    translation: [f64; 3],
    rotation_xyzw: [f64; 4],
}

/// Parses calibration.toml text; `path` is only used in errors.
pub fn parse_calibration(text: &str, path: &Path) -> Result<Extrinsics, ReadError> {
    let err = |loc, kind| ReadError::new(path, loc, kind);
    let file: CalibrationFile = toml::from_str(text).map_err(|e| {
        let loc = e
            .span()
            .map(|s| Location::Line(text[..s.start.min(text.len())].matches('\n').count() as u64 + 1))
            .unwrap_or(Location::File);
        err(loc, ReadErrorKind::Invalid(e.message().to_string()))
    })?;
    let r = file.radar_in_imu;
    if let Some(v) = r.translation.iter().chain(r.rotation_xyzw.iter()).find(|v| !v.is_finite()) {
        return Err(err(
            Location::File,
            ReadErrorKind::NonFinite { column: "radar_in_imu".into(), value: v.to_string() },
        ));
    }
    let rotation = unit_quaternion(r.rotation_xyzw).map_err(|k| err(Location::File, k))?;
    Ok(Extrinsics { translation: r.translation.into(), rotation })
}

/// Reads calibration.toml.
pub fn read_calibration(path: impl AsRef<Path>) -> Result<Extrinsics, ReadError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| ReadError::io(path, e))?;
    parse_calibration(&text, path)
}

/// Writes calibration.toml in the documented layout.
pub fn write_calibration(path: impl AsRef<Path>, e: &Extrinsics) -> Result<(), WriteError> {
    let path = path.as_ref();
    let q = e.rotation.as_ref();
    let t = e.translation;
    let text = format!(
        "# radar-to-IMU extrinsics: p_I = R_IR * p_R + translation (Hamilton quaternion x y z w)\n\
         [radar_in_imu]\ntranslation = [{:?}, {:?}, {:?}]\nrotation_xyzw = [{:?}, {:?}, {:?}, {:?}]\n",
        t.x, t.y, t.z, q.i, q.j, q.k, q.w
    );
    std::fs::write(path, text).map_err(|e| WriteError::new(path, e))
}
