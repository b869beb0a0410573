//! Why no rest period (or initial state) was found, with the numbers that decided it.

use super::windows::RestSensor;
use std::fmt;
use thiserror::Error;

/// Why a stationary stretch ended, or why it is not a rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StretchEnd {
    /// It lasts to the end of the samples.
    EndOfData,
    /// A sensor's mean moved: motion started.
    Moved {
        sensor: RestSensor,
        /// |mean after - mean before|, m/s^2 or rad/s.
        moved_by: f64,
        /// The span after the split that moved, s.
        within_s: f64,
        /// What the test allowed there, m/s^2 or rad/s.
        allowed: f64,
    },
    /// Still, but the mean specific force is not g: | |mean f| - g |, m/s^2.
    NotGravity { off_by: f64, allowed: f64 },
    /// Still, but turning: |mean angular rate|, rad/s.
    Rotating { rate: f64, allowed: f64 },
}

impl fmt::Display for StretchEnd {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            StretchEnd::EndOfData => write!(f, "then the samples end"),
            StretchEnd::Moved { sensor: RestSensor::Accelerometer, moved_by, within_s, allowed } => write!(
                f,
                "then the mean specific force moved by {moved_by:.3} m/s^2 within {within_s:.2} s ({allowed:.3} allowed)"
            ),
            StretchEnd::Moved { sensor: RestSensor::Gyroscope, moved_by, within_s, allowed } => write!(
                f,
                "then the mean angular rate moved by {moved_by:.4} rad/s within {within_s:.2} s ({allowed:.4} allowed)"
            ),
            StretchEnd::NotGravity { off_by, allowed } => {
                write!(f, "but its mean specific force is {off_by:.3} m/s^2 away from g ({allowed:.3} allowed)")
            }
            StretchEnd::Rotating { rate, allowed } => {
                write!(f, "but its mean angular rate is {rate:.4} rad/s ({allowed:.4} allowed for a gyro bias)")
            }
        }
    }
}

/// Why no rest period or initial state could be found.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum InitError {
    #[error("need at least 2 IMU samples to detect rest, got {0}")]
    TooFewSamples(usize),
    #[error("IMU timestamps are not strictly increasing at sample {0}")]
    UnorderedSamples(usize),
    #[error("rest detector settings: {0}")]
    InvalidSettings(&'static str),
    #[error(
        "no rest period of {needed_s:.2} s found: the longest stationary stretch lasts {longest_s:.2} s, \
         from {longest_from_s:.2} s into the IMU data; {ended}"
    )]
    NoRestPeriod {
        needed_s: f64,
        longest_s: f64,
        /// Start of the longest stretch, s after the first sample.
        longest_from_s: f64,
        ended: StretchEnd,
    },
    #[error("the rest-period statistics gave a covariance that is not positive definite")]
    Degenerate,
}
