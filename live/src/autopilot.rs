//! The autopilot input of `rio live`: MAVLink over UDP (listening, as MAVProxy's `udpin`)
//! or a serial telemetry port, read on a thread of its own. HIGHRES_IMU readings go to the
//! estimator (SCALED_IMU where the autopilot sends no HIGHRES_IMU), stamped on the
//! autopilot's clock, with their host receive times; TIMESYNC requests go out once a second
//! and their answers come back. Until IMU readings arrive, the thread asks for HIGHRES_IMU
//! at [`IMU_RATE_HZ`] (MAV_CMD_SET_MESSAGE_INTERVAL) every [`REQUEST_EVERY`].

use super::event::{HostClock, Input, LiveEvent};
use rio_mavlink::framing::Framer;
use rio_mavlink::imu::{decode_highres_imu, decode_scaled_imu, Timesync};
use rio_mavlink::messages::{CommandLong, MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY};
use rio_mavlink::parse::{MavParser, ParseEvent};
use sensors::io::{open_serial, SerialError, SerialPort};
use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::Duration;

/// The IMU rate asked of the autopilot, Hz.
pub const IMU_RATE_HZ: f64 = 200.0;
/// Host time between IMU stream requests while no reading has come.
pub const REQUEST_EVERY: Duration = Duration::from_secs(2);
/// Host time between TIMESYNC requests.
pub const TIMESYNC_EVERY: Duration = Duration::from_secs(1);
const READ_TIMEOUT: Duration = Duration::from_millis(50);

/// Where the autopilot's MAVLink comes in: `udp:ADDRESS:PORT` (listen there; the autopilot
/// or a router sends to it) or `serial:DEVICE:BAUD`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum AutopilotLink {
    Udp { listen: SocketAddr },
    Serial { device: String, baud: u32 },
}

/// A link that is neither `udp:ADDRESS:PORT` nor `serial:DEVICE:BAUD`, saying what is wrong.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AutopilotLinkError {
    /// Not of either form (or a baud rate that is not a positive number).
    #[error(
        "'{0}': expected udp:ADDRESS:PORT (e.g. udp:0.0.0.0:14550) or serial:DEVICE:BAUD \
         (e.g. serial:/dev/ttyAMA0:921600)"
    )]
    Syntax(String),
    /// A UDP address that does not resolve.
    #[error("'{given}': {reason}")]
    Resolve {
        /// The link as given.
        given: String,
        /// The resolver's error.
        reason: String,
    },
}

/// Why the autopilot link cannot be opened.
#[derive(Debug, thiserror::Error)]
pub enum AutopilotError {
    /// The UDP address cannot be bound.
    #[error("cannot listen on udp:{listen}: {source}")]
    Listen {
        /// The address.
        listen: SocketAddr,
        /// The socket's error.
        source: std::io::Error,
    },
    /// The socket's read timeout cannot be set.
    #[error("udp:{listen}: cannot set the read timeout: {source}")]
    ReadTimeout {
        /// The address.
        listen: SocketAddr,
        /// The socket's error.
        source: std::io::Error,
    },
    /// The serial port cannot be opened.
    #[error(transparent)]
    Serial(#[from] SerialError),
}

impl std::str::FromStr for AutopilotLink {
    type Err = AutopilotLinkError;

    fn from_str(s: &str) -> Result<Self, AutopilotLinkError> {
        let bad = || AutopilotLinkError::Syntax(s.to_string());
        let (scheme, rest) = s.split_once(':').ok_or_else(bad)?;
        match scheme {
            "udp" => {
                let listen = rest
                    .to_socket_addrs()
                    .map_err(|e| AutopilotLinkError::Resolve { given: s.to_string(), reason: e.to_string() })?
                    .next()
                    .ok_or_else(bad)?;
                Ok(AutopilotLink::Udp { listen })
            }
            "serial" => {
                let (device, baud) = rest.rsplit_once(':').ok_or_else(bad)?;
                let baud = baud.parse::<u32>().ok().filter(|b| *b > 0).ok_or_else(bad)?;
                if device.is_empty() {
                    return Err(bad());
                }
                Ok(AutopilotLink::Serial { device: device.to_string(), baud })
            }
            _ => Err(bad()),
        }
    }
}

impl std::fmt::Display for AutopilotLink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AutopilotLink::Udp { listen } => write!(f, "udp:{listen}"),
            AutopilotLink::Serial { device, baud } => write!(f, "serial:{device}:{baud}"),
        }
    }
}

/// The open link: a socket that answers whoever sent last, or a serial port.
enum Port {
    Udp { socket: UdpSocket, peer: Option<SocketAddr> },
    Serial(Box<dyn SerialPort>),
}

impl Port {
    fn open(link: &AutopilotLink) -> Result<Port, AutopilotError> {
        match link {
            AutopilotLink::Udp { listen } => {
                let listen = *listen;
                let socket = UdpSocket::bind(listen).map_err(|source| AutopilotError::Listen { listen, source })?;
                socket
                    .set_read_timeout(Some(READ_TIMEOUT))
                    .map_err(|source| AutopilotError::ReadTimeout { listen, source })?;
                Ok(Port::Udp { socket, peer: None })
            }
            AutopilotLink::Serial { device, baud } => Ok(Port::Serial(open_serial(device, *baud)?)),
        }
    }

    /// Bytes received, 0 when the read timed out.
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let got = match self {
            Port::Udp { socket, peer } => socket.recv_from(buf).map(|(n, from)| {
                *peer = Some(from);
                n
            }),
            Port::Serial(port) => port.read(buf),
        };
        match got {
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted) => Ok(0),
            other => other,
        }
    }

    /// Sends one packet; over UDP only once the autopilot has been heard (its address).
    fn send(&mut self, packet: &[u8]) -> std::io::Result<()> {
        match self {
            Port::Udp { socket, peer: Some(p) } => socket.send_to(packet, *p).map(|_| ()),
            Port::Udp { peer: None, .. } => Ok(()),
            Port::Serial(port) => port.write_all(packet),
        }
    }
}

/// Opens the link (an error at once for a bad one) and reads it on a thread until `stop`.
pub fn spawn(
    link: &AutopilotLink,
    system_id: u8,
    clock: HostClock,
    tx: Sender<LiveEvent>,
    stop: Arc<AtomicBool>,
) -> Result<std::thread::JoinHandle<()>, AutopilotError> {
    let port = Port::open(link)?;
    let framer = Framer::new(system_id, MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY);
    let thread = std::thread::Builder::new()
        .name("autopilot".into())
        .spawn(move || Reader { port, framer, clock, tx, highres: false, imu_seen: false }.run(&stop));
    Ok(thread.expect("the autopilot thread starts"))
}

struct Reader {
    port: Port,
    framer: Framer,
    clock: HostClock,
    tx: Sender<LiveEvent>,
    /// A HIGHRES_IMU has come: SCALED_IMU is then ignored.
    highres: bool,
    imu_seen: bool,
}

impl Reader {
    fn run(mut self, stop: &AtomicBool) {
        let mut parser = MavParser::new();
        let mut buf = vec![0u8; 4096];
        let (mut next_sync, mut next_request) = (0i64, 0i64);
        let mut target = (1u8, 1u8);
        while !stop.load(Ordering::Relaxed) {
            let now = self.clock.now_ns();
            if now >= next_sync {
                self.send(&Timesync { tc1: 0, ts1: now });
                next_sync = now + TIMESYNC_EVERY.as_nanos() as i64;
            }
            if !self.imu_seen && now >= next_request {
                let interval_us = (1e6 / IMU_RATE_HZ) as f32;
                self.send(&CommandLong::set_message_interval(target.0, target.1, 105, interval_us));
                next_request = now + REQUEST_EVERY.as_nanos() as i64;
            }
            match self.port.read(&mut buf) {
                Ok(n) => parser.push(&buf[..n]),
                Err(e) => {
                    if !self.warn(format!("MAVLink link: {e}")) {
                        return;
                    }
                    std::thread::sleep(Duration::from_millis(200));
                }
            }
            let received_ns = self.clock.now_ns();
            while let Some(event) = parser.next_event() {
                let ok = match event {
                    ParseEvent::Packet(p) => {
                        if p.message_id == 0 && p.component_id == 1 {
                            target = (p.system_id, p.component_id); // the autopilot's heartbeat
                        }
                        self.on_packet(p.message_id, &p.payload, received_ns)
                    }
                    ParseEvent::Warning(w) => self.warn(w.to_string()),
                };
                if !ok {
                    return;
                }
            }
        }
    }

    /// Forwards what the estimator needs; false once nobody listens.
    fn on_packet(&mut self, message_id: u32, payload: &[u8], received_ns: i64) -> bool {
        let reading = match message_id {
            105 => {
                self.highres = true;
                decode_highres_imu(payload)
            }
            26 if !self.highres => decode_scaled_imu(payload),
            111 => {
                return match Timesync::decode(payload) {
                    // tc1 = 0 is a request (from the autopilot); a reply echoes our ts1.
                    Ok(t) if t.tc1 != 0 => {
                        self.tx.send(LiveEvent::TimesyncReply { tc1: t.tc1, ts1: t.ts1, received_ns }).is_ok()
                    }
                    _ => true,
                };
            }
            _ => return true,
        };
        match reading {
            Ok(imu) => {
                self.imu_seen = true;
                self.tx.send(LiveEvent::Imu { sample: imu.to_sample(), received_ns }).is_ok()
            }
            Err(e) => self.warn(e.to_string()),
        }
    }

    fn send<M: rio_mavlink::framing::MavMessage>(&mut self, msg: &M) {
        let packet = self.framer.frame(msg);
        // A failed request is tried again at the next period; the IMU input does not depend on it.
        let _ = self.port.send(&packet);
    }

    fn warn(&self, text: String) -> bool {
        self.tx.send(LiveEvent::Warning { input: Input::Autopilot, text }).is_ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_parse_and_say_what_is_wrong() {
        assert_eq!(
            "udp:127.0.0.1:14550".parse::<AutopilotLink>(),
            Ok(AutopilotLink::Udp { listen: "127.0.0.1:14550".parse().unwrap() })
        );
        assert_eq!(
            "serial:/dev/ttyAMA0:921600".parse::<AutopilotLink>(),
            Ok(AutopilotLink::Serial { device: "/dev/ttyAMA0".into(), baud: 921_600 })
        );
        for bad in ["tcp:1.2.3.4:5", "udp:nowhere", "serial:/dev/ttyS0", "serial::9600", "serial:/dev/x:fast", ""] {
            let e = bad.parse::<AutopilotLink>().expect_err(bad);
            assert!(
                matches!(&e, AutopilotLinkError::Syntax(s) | AutopilotLinkError::Resolve { given: s, .. } if s == bad)
            );
            assert!(e.to_string().contains(bad) || bad.is_empty(), "{e}");
        }
    }
}
