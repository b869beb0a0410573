//! Heuristic unit checks on IMU data: warnings, never errors.
//!
//! An accelerometer in g shows a mean |accel| near 1 instead of 9.81 over the first samples
//! (whatever the motion, gravity dominates on average). A gyroscope in deg/s shows |gyro|
//! above 35 rad/s (about 2000 deg/s, beyond most MEMS ranges) for many samples in a row.

use super::report::{ReadReport, Warning};
use crate::data::ImuSample;

/// Samples averaged for the accelerometer check.
pub const ACCEL_CHECK_SAMPLES: usize = 200;
/// |gyro| above this, in rad/s, is implausible.
pub const GYRO_LIMIT_RAD_S: f64 = 35.0;
/// Consecutive implausible samples before warning.
pub const GYRO_CONSECUTIVE: usize = 20;

#[derive(Default)]
pub struct UnitCheck {
    accel_sum: f64,
    accel_n: usize,
    accel_done: bool,
    gyro_run: usize,
    gyro_warned: bool,
}

impl UnitCheck {
    pub fn observe(&mut self, s: &ImuSample, report: &mut ReadReport) {
        if !self.accel_done {
            self.accel_sum += s.accel.norm();
            self.accel_n += 1;
            if self.accel_n == ACCEL_CHECK_SAMPLES {
                self.finish_accel(report);
            }
        }
        if s.gyro.norm() > GYRO_LIMIT_RAD_S {
            self.gyro_run += 1;
            if self.gyro_run == GYRO_CONSECUTIVE && !self.gyro_warned {
                self.gyro_warned = true;
                report.warn(Warning::GyroLooksLikeDegrees {
                    time: s.t,
                    norm: s.gyro.norm(),
                    consecutive: self.gyro_run,
                });
            }
        } else {
            self.gyro_run = 0;
        }
    }

    /// Runs the accelerometer check on what was seen if the stream ended early.
    pub fn finish(&mut self, report: &mut ReadReport) {
        if !self.accel_done && self.accel_n >= 10 {
            self.finish_accel(report);
        }
    }

    fn finish_accel(&mut self, report: &mut ReadReport) {
        self.accel_done = true;
        let mean = self.accel_sum / self.accel_n as f64;
        if (0.5..2.0).contains(&mean) {
            report.warn(Warning::AccelLooksLikeG { mean_norm: mean, samples: self.accel_n });
        }
    }
}
