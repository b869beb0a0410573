//! Parsing of numeric text fields, shared by the text readers.

use super::error::ReadErrorKind;
use eskf::Time;

/// A finite f64, or an error naming the column.
pub(crate) fn finite(column: &str, text: &str) -> Result<f64, ReadErrorKind> {
    let t = text.trim();
    let v: f64 = t.parse().map_err(|_| ReadErrorKind::BadNumber { column: column.into(), text: t.into() })?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ReadErrorKind::NonFinite { column: column.into(), value: t.into() })
    }
}

/// Exact decimal seconds.
pub(crate) fn time(column: &str, text: &str) -> Result<Time, ReadErrorKind> {
    let t = text.trim();
    Time::parse_seconds(t).ok_or_else(|| {
        if t.parse::<f64>().is_ok() {
            ReadErrorKind::NonFinite { column: column.into(), value: t.into() }
        } else {
            ReadErrorKind::BadNumber { column: column.into(), text: t.into() }
        }
    })
}

/// A unit quaternion from x, y, z, w, normalised when within 1e-3 of unit norm.
pub(crate) fn unit_quaternion(xyzw: [f64; 4]) -> Result<nalgebra::UnitQuaternion<f64>, ReadErrorKind> {
    let q = nalgebra::Quaternion::new(xyzw[3], xyzw[0], xyzw[1], xyzw[2]);
    let n = q.norm();
    if !n.is_finite() || (n - 1.0).abs() > 1e-3 {
        return Err(ReadErrorKind::Invalid(format!("quaternion {xyzw:?} (x, y, z, w) has norm {n}, expected 1")));
    }
    // Keep the written values bit for bit when they are unit to rounding, so files round-trip.
    if (n - 1.0).abs() < 1e-12 {
        Ok(nalgebra::UnitQuaternion::new_unchecked(q))
    } else {
        Ok(nalgebra::UnitQuaternion::from_quaternion(q))
    }
}
