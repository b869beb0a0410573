//! What the input threads of `rio live` hand to the estimator's thread, and the host clock
//! they stamp it with.

use sensors::{ImuSample, RadarScan};
use std::fmt;
use std::time::Instant;

/// A monotonic host clock in ns, shared by the input threads (one origin for all).
#[derive(Clone, Copy, Debug)]
pub struct HostClock {
    origin: Instant,
}

impl HostClock {
    pub fn start() -> Self {
        HostClock { origin: Instant::now() }
    }

    pub fn now_ns(&self) -> i64 {
        self.origin.elapsed().as_nanos() as i64
    }
}

/// Which input said something.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    Radar,
    Autopilot,
}

impl Input {
    pub fn name(self) -> &'static str {
        match self {
            Input::Radar => "radar",
            Input::Autopilot => "autopilot",
        }
    }
}

/// A warning of an input thread as the session keeps it. `Display` reads `INPUT: TEXT`
/// (e.g. `radar: data port /dev/ttyACM1: broken pipe; reopening`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InputWarning {
    /// Which input said it.
    pub input: Input,
    /// What it said.
    pub text: String,
}

impl fmt::Display for InputWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.input.name(), self.text)
    }
}

/// One message from an input thread.
#[derive(Clone, Debug)]
pub enum LiveEvent {
    /// An IMU reading on the autopilot's clock (`sample.t`), received at host time `received_ns`.
    Imu { sample: ImuSample, received_ns: i64 },
    /// A TIMESYNC answer to our request sent at host time `ts1`.
    TimesyncReply { tc1: i64, ts1: i64, received_ns: i64 },
    /// A radar scan on the host's clock (receive time less the configured latency).
    Scan { scan: RadarScan },
    /// Something a person in the field should know (a resynchronised stream, a lost port).
    Warning { input: Input, text: String },
}
