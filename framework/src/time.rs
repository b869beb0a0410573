//! Timestamps as integer nanoseconds.
//!
//! Recordings use Unix-epoch seconds (about 1.7e9). An `f64` holds those to
//! about 0.2 microseconds, which is too coarse for 200 Hz intervals computed as
//! differences. `Time` keeps integer nanoseconds and only turns differences
//! into seconds.

use serde::{Deserialize, Serialize};
use std::fmt;

/// A point in time, in integer nanoseconds since an arbitrary epoch (usually Unix).
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default, Serialize, Deserialize)]
pub struct Time(pub i64);

impl Time {
    /// The epoch, 0 ns.
    pub const ZERO: Time = Time(0);

    /// From integer nanoseconds since the epoch.
    pub fn from_nanos(ns: i64) -> Self {
        Time(ns)
    }

    /// From floating seconds, rounded to the nearest nanosecond. Prefer
    /// [`Time::parse_seconds`] for text, which is exact.
    pub fn from_secs_f64(s: f64) -> Self {
        Time((s * 1e9).round() as i64)
    }

    /// Integer nanoseconds since the epoch.
    pub fn nanos(self) -> i64 {
        self.0
    }

    /// Seconds since the epoch as an `f64` (to about 0.2 µs at Unix times); for
    /// intervals use [`Time::seconds_since`].
    pub fn as_secs_f64(self) -> f64 {
        // Split so that large epochs keep their sub-microsecond part.
        let secs = self.0.div_euclid(1_000_000_000);
        let frac = self.0.rem_euclid(1_000_000_000);
        secs as f64 + frac as f64 * 1e-9
    }

    /// `self - earlier`, in seconds, computed exactly before conversion.
    pub fn seconds_since(self, earlier: Time) -> f64 {
        (self.0 - earlier.0) as f64 * 1e-9
    }

    /// `self + dt` seconds.
    pub fn plus_seconds(self, dt: f64) -> Time {
        Time(self.0 + (dt * 1e9).round() as i64)
    }

    /// Parses decimal seconds (`1700000000.005`, `-3`, `1.5e-3`) exactly where
    /// the text has at most nine decimals. Returns `None` for anything that is
    /// not a finite number.
    pub fn parse_seconds(text: &str) -> Option<Time> {
        let t = text.trim();
        if t.is_empty() {
            return None;
        }
        if t.contains(['e', 'E']) {
            let v: f64 = t.parse().ok()?;
            return (v.is_finite() && v.abs() < 9.2e9).then(|| Time::from_secs_f64(v));
        }
        let (neg, body) = match t.as_bytes()[0] {
            b'-' => (true, &t[1..]),
            b'+' => (false, &t[1..]),
            _ => (false, t),
        };
        let (int_part, frac_part) = body.split_once('.').unwrap_or((body, ""));
        if int_part.is_empty() && frac_part.is_empty() {
            return None;
        }
        if !int_part.bytes().all(|b| b.is_ascii_digit()) || !frac_part.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let secs: i64 = if int_part.is_empty() { 0 } else { int_part.parse().ok()? };
        let mut frac_ns: i64 = 0;
        let mut scale = 100_000_000;
        for (i, b) in frac_part.bytes().enumerate() {
            let d = (b - b'0') as i64;
            if i < 9 {
                frac_ns += d * scale;
                scale /= 10;
            } else if i == 9 && d >= 5 {
                frac_ns += 1; // round half up on the tenth decimal
                break;
            } else {
                break;
            }
        }
        let ns = secs.checked_mul(1_000_000_000)?.checked_add(frac_ns)?;
        Some(Time(if neg { -ns } else { ns }))
    }
}

impl fmt::Debug for Time {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Time({})", self)
    }
}

impl fmt::Display for Time {
    /// Decimal seconds with nine decimals, exact.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let sign = if self.0 < 0 { "-" } else { "" };
        let a = self.0.unsigned_abs();
        write!(f, "{}{}.{:09}", sign, a / 1_000_000_000, a % 1_000_000_000)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_epoch_seconds_exactly() {
        let t = Time::parse_seconds("1700000000.005").unwrap();
        assert_eq!(t.0, 1_700_000_000_005_000_000);
        assert_eq!(t.to_string(), "1700000000.005000000");
        let u = Time::parse_seconds("1700000000.010").unwrap();
        assert_eq!(u.seconds_since(t), 0.005);
    }

    #[test]
    fn parses_signs_exponents_and_rejects_garbage() {
        assert_eq!(Time::parse_seconds("-1.5").unwrap().0, -1_500_000_000);
        assert_eq!(Time::parse_seconds("1.5e-3").unwrap().0, 1_500_000);
        assert_eq!(Time::parse_seconds(".25").unwrap().0, 250_000_000);
        for bad in ["", "nan", "inf", "1.2.3", "abc", "1e400", "-", "."] {
            assert!(Time::parse_seconds(bad).is_none(), "{bad}");
        }
    }
}
