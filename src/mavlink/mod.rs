//! A MAVLink 2 bridge: the estimate sent to a PX4 or ArduPilot autopilot as ODOMETRY
//! (id 331) messages over UDP, with a HEARTBEAT (id 0) once a second.
//!
//! One concept per file:
//! - [`framing`]: MAVLink 2 packets (header, payload truncation, CRC-16/MCRF4XX with CRC_EXTRA);
//! - [`messages`]: the ODOMETRY and HEARTBEAT payloads (field order from pymavlink's common.xml);
//! - [`convert`]: our world (z up, taken as ENU) and IMU body (FLU) to MAVLink's NED / FRD;
//! - [`udp`]: the `udp:HOST:PORT` endpoint and the socket;
//! - [`bridge`]: estimates to messages, with the send rate limit and the pacing.
//!
//! The framing is hand-written (about 60 lines) rather than taken from a crate: the
//! `mavlink` crate generates every dialect's messages at build time, which is a heavy
//! build for the two messages needed here, and the wire format is small and fixed.
//! It is tested against packets encoded by pymavlink, and tests/mavlink/check_odometry.py
//! decodes what `rio run --mavlink` sends with pymavlink. docs/flight-stack.md has the
//! formulas and the autopilot parameters.

pub mod bridge;
pub mod convert;
pub mod framing;
pub mod messages;
pub mod udp;

pub use bridge::{Bridge, BridgeConfig, BridgeStats, GyroCursor, Pace};
pub use convert::{to_odometry, MavFrameChoice};
pub use framing::{crc_x25, Framer};
pub use messages::{Heartbeat, Odometry};
pub use udp::{Endpoint, EndpointError, UdpSink};
