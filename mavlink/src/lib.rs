//! A MAVLink 2 bridge: the estimate sent to a PX4 or ArduPilot autopilot as ODOMETRY
//! (id 331) messages over UDP, with a HEARTBEAT (id 0) once a second.
//!
//! One concept per file:
//! - [`framing`]: MAVLink 2 packets (header, payload truncation, CRC-16/MCRF4XX with CRC_EXTRA);
//! - [`messages`]: the ODOMETRY and HEARTBEAT payloads (field order from pymavlink's common.xml);
//! - [`convert`]: our world (z up, taken as ENU) and IMU body (FLU) to MAVLink's NED / FRD;
//! - [`udp`]: the `udp:HOST:PORT` endpoint and the socket;
//! - [`bridge`]: estimates to messages, with the send rate limit and the pacing;
//! - [`parse`]: MAVLink 1 and 2 packets out of received bytes, CRC-checked;
//! - [`imu`]: the HIGHRES_IMU, SCALED_IMU and TIMESYNC messages `rio live` reads;
//! - [`clock`]: the autopilot's clock against the host's (TIMESYNC, or receive times).
//!
//! The framing is hand-written (about 60 lines) rather than taken from a crate: the
//! `mavlink` crate generates every dialect's messages at build time, which is a heavy
//! build for the two messages needed here, and the wire format is small and fixed.
//! It is tested against packets encoded by pymavlink, and tests/mavlink/check_odometry.py
//! decodes what `rio run --mavlink` sends with pymavlink. docs/flight-stack.md has the
//! formulas and the autopilot parameters.

pub mod bridge;
pub mod clock;
pub mod convert;
pub mod framing;
pub mod imu;
pub mod messages;
pub mod parse;
pub mod udp;

pub use bridge::{Bridge, BridgeConfig, BridgeError, BridgeStats, GyroCursor, Pace};
pub use convert::{to_odometry, MavFrameChoice};
pub use framing::{crc_x25, Framer};
pub use messages::{CommandLong, Heartbeat, Odometry};
pub use udp::{Endpoint, EndpointError, UdpSink};
