//! Shared test content: a short recording whose values survive float32 point clouds exactly.
#![allow(dead_code)]

use nalgebra::{UnitQuaternion, Vector3};
use sensors::io::ReadError;
use sensors::{BaroSample, ImuSample, RadarPoint, RadarScan, Record, StampedPose, Time};

pub const T0: i64 = 1_700_000_000_000_000_000;

/// 1 s: IMU at 200 Hz, radar at 10 Hz (5 points each, with intensity), ground truth at 50 Hz,
/// barometer at 50 Hz (2 ms after an IMU sample).
pub fn sample_records() -> Vec<Record> {
    let mut v = Vec::new();
    for i in 0..200i64 {
        let t = Time(T0 + i * 5_000_000);
        let f = i as f64;
        v.push(Record::Imu(ImuSample {
            t,
            accel: Vector3::new(0.01 * f.sin(), -0.02, 9.81 + 0.001 * f),
            gyro: Vector3::new(0.1, -0.05 * f.cos(), 0.003 * f),
        }));
        if i % 4 == 0 {
            let q = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.01 * f);
            v.push(Record::GroundTruth(StampedPose { t, position: Vector3::new(0.1 * f, 0.0, 1.0), orientation: q }));
        }
    }
    for k in 0..10i64 {
        // Scans fall between IMU samples, 1 ms after one.
        let t = Time(T0 + k * 100_000_000 + 1_000_000);
        let points = (0..5)
            .map(|j| RadarPoint {
                position: Vector3::new(1.0 + j as f64 * 0.5, -0.25 * j as f64, 0.125),
                doppler: -0.75 + 0.0625 * k as f64,
                intensity: Some(10.0 + j as f64),
            })
            .collect();
        v.push(Record::Radar(RadarScan { t, points }));
    }
    for k in 0..50i64 {
        let t = Time(T0 + k * 20_000_000 + 2_000_000);
        v.push(Record::Baro(BaroSample { t, pressure_pa: 101_300.0 - 0.37 * k as f64 + 0.05 * (k as f64).sin() }));
    }
    v.sort_by_key(|r| {
        let rank = match r {
            Record::Imu(_) => 0,
            Record::Radar(_) => 1,
            Record::GroundTruth(_) => 2,
            Record::Baro(_) => 3,
        };
        (r.time(), rank)
    });
    v
}

pub fn collect(it: impl Iterator<Item = Result<Record, ReadError>>) -> Vec<Record> {
    it.collect::<Result<Vec<_>, _>>().expect("read without error")
}

/// The first error of a stream, or a panic naming what was read instead.
pub fn first_error(it: impl Iterator<Item = Result<Record, ReadError>>) -> ReadError {
    let mut n = 0;
    for r in it {
        match r {
            Ok(_) => n += 1,
            Err(e) => return e,
        }
    }
    panic!("expected an error, read {n} records");
}

/// Equal streams, reporting the first difference only (streams are long).
pub fn assert_same(a: &[Record], b: &[Record]) {
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert_eq!(x, y, "first difference at record {i}");
    }
    assert_eq!(a.len(), b.len(), "lengths differ");
}
