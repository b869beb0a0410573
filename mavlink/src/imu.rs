//! The messages `rio live` reads from the autopilot: HIGHRES_IMU (#105) and SCALED_IMU (#26),
//! and TIMESYNC (#111), which it also sends. Field layouts are pymavlink 2.4.50's
//! common.xml in wire order (sorted by type size, extensions last); payloads come from
//! [`parse`](super::parse), zero-filled to their full length.
//!
//! Both IMU messages give the body frame as FRD (x forward, y right, z down) and the
//! accelerometer as specific force (about −9.81 m/s² on z at rest); the estimator's IMU frame
//! is FLU (docs/conventions.md), so `(x, y, z)_FLU = (x, −y, −z)_FRD` for both vectors.

use super::framing::MavMessage;
use eskf::Time;
use nalgebra::Vector3;
use sensors::ImuSample;

/// HIGHRES_IMU `fields_updated` bits of the accelerometer and gyroscope (xacc..zgyro).
pub const ACCEL_GYRO_BITS: u16 = 0x3F;
/// Standard gravity, m/s² (SCALED_IMU counts milli-g).
const G: f64 = 9.80665;

/// An IMU reading in the autopilot's clock and body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AutopilotImu {
    /// Time since the autopilot booted, µs.
    pub time_usec: u64,
    /// Specific force, FRD, m/s².
    pub accel_frd: Vector3<f64>,
    /// Angular rate, FRD, rad/s.
    pub gyro_frd: Vector3<f64>,
}

impl AutopilotImu {
    /// The sample in the estimator's IMU frame (FLU), stamped in the autopilot's clock.
    pub fn to_sample(&self) -> ImuSample {
        let flu = |v: Vector3<f64>| Vector3::new(v.x, -v.y, -v.z);
        ImuSample { t: Time(self.time_usec as i64 * 1000), accel: flu(self.accel_frd), gyro: flu(self.gyro_frd) }
    }
}

/// Why a message's payload gives no reading.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImuMessageError {
    #[error("HIGHRES_IMU without a fresh accelerometer and gyroscope (fields_updated {0:#06x})")]
    NotUpdated(u16),
    #[error("{message} with a non-finite reading")]
    NotFinite { message: &'static str },
    #[error("{message} payload of {len} bytes, expected {expected}")]
    Length { message: &'static str, len: usize, expected: usize },
}

fn f32_at(p: &[u8], at: usize) -> f64 {
    f64::from(f32::from_le_bytes([p[at], p[at + 1], p[at + 2], p[at + 3]]))
}

fn i16_at(p: &[u8], at: usize) -> f64 {
    f64::from(i16::from_le_bytes([p[at], p[at + 1]]))
}

fn check_len(message: &'static str, p: &[u8], expected: usize) -> Result<(), ImuMessageError> {
    match p.len() == expected {
        true => Ok(()),
        false => Err(ImuMessageError::Length { message, len: p.len(), expected }),
    }
}

/// HIGHRES_IMU: time_usec u64, then the f32s xacc yacc zacc xgyro ygyro zgyro (m/s², rad/s),
/// the magnetometer, pressures and temperature, fields_updated u16, id u8.
pub fn decode_highres_imu(p: &[u8]) -> Result<AutopilotImu, ImuMessageError> {
    check_len("HIGHRES_IMU", p, 63)?;
    let fields = u16::from_le_bytes([p[60], p[61]]);
    if fields & ACCEL_GYRO_BITS != ACCEL_GYRO_BITS {
        return Err(ImuMessageError::NotUpdated(fields));
    }
    let v = |at: usize| Vector3::new(f32_at(p, at), f32_at(p, at + 4), f32_at(p, at + 8));
    let imu = AutopilotImu {
        time_usec: u64::from_le_bytes(p[0..8].try_into().expect("8 bytes")),
        accel_frd: v(8),
        gyro_frd: v(20),
    };
    finite("HIGHRES_IMU", imu)
}

/// SCALED_IMU: time_boot_ms u32, then the i16s xacc yacc zacc (milli-g), xgyro ygyro zgyro
/// (mrad/s), the magnetometer, temperature.
pub fn decode_scaled_imu(p: &[u8]) -> Result<AutopilotImu, ImuMessageError> {
    check_len("SCALED_IMU", p, 24)?;
    let v = |at: usize, scale: f64| Vector3::new(i16_at(p, at), i16_at(p, at + 2), i16_at(p, at + 4)) * scale;
    let imu = AutopilotImu {
        time_usec: u64::from(u32::from_le_bytes(p[0..4].try_into().expect("4 bytes"))) * 1000,
        accel_frd: v(4, G / 1000.0),
        gyro_frd: v(10, 1e-3),
    };
    finite("SCALED_IMU", imu)
}

fn finite(message: &'static str, imu: AutopilotImu) -> Result<AutopilotImu, ImuMessageError> {
    match imu.accel_frd.iter().chain(imu.gyro_frd.iter()).all(|c| c.is_finite()) {
        true => Ok(imu),
        false => Err(ImuMessageError::NotFinite { message }),
    }
}

/// TIMESYNC: `tc1` and `ts1`, ns. A request has `tc1 = 0` and the sender's time in `ts1`;
/// the reply carries the responder's time in `tc1` and the request's `ts1` back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Timesync {
    pub tc1: i64,
    pub ts1: i64,
}

impl Timesync {
    pub fn decode(p: &[u8]) -> Result<Self, ImuMessageError> {
        check_len("TIMESYNC", p, 18)?;
        let i64_at = |at: usize| i64::from_le_bytes(p[at..at + 8].try_into().expect("8 bytes"));
        Ok(Timesync { tc1: i64_at(0), ts1: i64_at(8) })
    }
}

impl MavMessage for Timesync {
    const ID: u32 = 111;
    const CRC_EXTRA: u8 = 34;
    fn payload(&self) -> Vec<u8> {
        let mut p = Vec::with_capacity(16);
        p.extend_from_slice(&self.tc1.to_le_bytes());
        p.extend_from_slice(&self.ts1.to_le_bytes());
        p
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::framing::Framer;
    use crate::parse::{MavParser, ParseEvent};

    // Packets encoded by pymavlink 2.4.50 (`MAVLink(None, 1, 1)`, MAVLink 2):
    // highres_imu(1234567, 0.1, 0.2, -9.81, 0.01, -0.02, 0.03, 0 x7, fields_updated 0x3F, id 0)
    const HIGHRES: [u8; 73] = [
        253, 61, 0, 0, 0, 1, 1, 105, 0, 0, 135, 214, 18, 0, 0, 0, 0, 0, 205, 204, 204, 61, 205, 204, 76, 62, 195, 245,
        28, 193, 10, 215, 35, 60, 10, 215, 163, 188, 143, 194, 245, 60, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
        0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 63, 189, 130,
    ];
    // scaled_imu(4321, 10, -20, -1000, 5, -6, 7, 0, 0, 0, 0)
    const SCALED: [u8; 27] =
        [253, 15, 0, 0, 0, 1, 1, 26, 0, 0, 225, 16, 0, 0, 10, 0, 236, 255, 24, 252, 5, 0, 250, 255, 7, 203, 52];
    // timesync(0, 123456789)
    const TIMESYNC: [u8; 24] = [253, 12, 0, 0, 0, 1, 1, 111, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 21, 205, 91, 7, 97, 234];

    fn payload(bytes: &[u8]) -> Vec<u8> {
        let mut p = MavParser::new();
        p.push(bytes);
        match p.next_event() {
            Some(ParseEvent::Packet(packet)) => packet.payload,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn highres_imu_from_pymavlink_in_flu() {
        let imu = decode_highres_imu(&payload(&HIGHRES)).unwrap();
        assert_eq!(imu.time_usec, 1_234_567);
        let s = imu.to_sample();
        assert_eq!(s.t, Time(1_234_567_000));
        let close = |a: Vector3<f64>, b: [f64; 3]| (a - Vector3::from(b)).norm() < 1e-6;
        assert!(close(s.accel, [0.1, -0.2, 9.81]), "{:?}", s.accel);
        assert!(close(s.gyro, [0.01, 0.02, -0.03]), "{:?}", s.gyro);
    }

    #[test]
    fn scaled_imu_from_pymavlink_in_si_units() {
        let imu = decode_scaled_imu(&payload(&SCALED)).unwrap();
        assert_eq!(imu.time_usec, 4_321_000);
        assert!((imu.accel_frd - Vector3::new(0.01, -0.02, -1.0) * G).norm() < 1e-9);
        assert!((imu.gyro_frd - Vector3::new(0.005, -0.006, 0.007)).norm() < 1e-12);
    }

    #[test]
    fn timesync_round_trips_with_pymavlink_bytes() {
        assert_eq!(Timesync::decode(&payload(&TIMESYNC)).unwrap(), Timesync { tc1: 0, ts1: 123_456_789 });
        let mut framer = Framer::new(1, 1);
        assert_eq!(framer.frame(&Timesync { tc1: 0, ts1: 123_456_789 }), TIMESYNC.to_vec());
    }

    #[test]
    fn stale_or_broken_readings_are_errors() {
        let mut p = payload(&HIGHRES);
        p[60] = 0x07; // accelerometer only
        assert_eq!(decode_highres_imu(&p), Err(ImuMessageError::NotUpdated(0x07)));
        let mut p = payload(&HIGHRES);
        p[8..12].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(decode_highres_imu(&p), Err(ImuMessageError::NotFinite { .. })));
        assert!(matches!(decode_scaled_imu(&[0; 3]), Err(ImuMessageError::Length { .. })));
    }
}
