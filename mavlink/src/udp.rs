//! The UDP endpoint `udp:HOST:PORT` and the socket the packets go out of: one MAVLink packet
//! per datagram, sent from an ephemeral local port (autopilots and MAVProxy answer to it).

use std::fmt;
use std::net::{SocketAddr, ToSocketAddrs, UdpSocket};
use std::str::FromStr;

/// Where to send: `udp:HOST:PORT`, HOST a name, an IPv4 address or a bracketed IPv6 address.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Endpoint {
    pub host: String,
    pub port: u16,
}

/// A bad endpoint or one that cannot be opened, saying what and where.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum EndpointError {
    #[error("'{0}': expected udp:HOST:PORT, e.g. udp:127.0.0.1:14580")]
    Syntax(String),
    #[error("'{given}': unsupported transport '{scheme}' (only udp:HOST:PORT)")]
    Scheme { given: String, scheme: String },
    #[error("'{0}': the host is empty")]
    EmptyHost(String),
    #[error("'{given}': the port '{port}' is not a number in 1..=65535")]
    Port { given: String, port: String },
    #[error("'{given}': cannot resolve the host: {reason}")]
    Resolve { given: String, reason: String },
    #[error("'{given}': cannot open a UDP socket: {reason}")]
    Socket { given: String, reason: String },
}

impl FromStr for Endpoint {
    type Err = EndpointError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let Some((scheme, rest)) = s.split_once(':') else {
            return Err(EndpointError::Syntax(s.to_string()));
        };
        if scheme != "udp" {
            return Err(EndpointError::Scheme { given: s.to_string(), scheme: scheme.to_string() });
        }
        let Some((host, port)) = rest.rsplit_once(':') else {
            return Err(EndpointError::Syntax(s.to_string()));
        };
        // An IPv6 address comes in brackets, so its own colons are not taken for the port's.
        let host = match host.strip_prefix('[') {
            Some(h) => h.strip_suffix(']').ok_or_else(|| EndpointError::Syntax(s.to_string()))?,
            None if host.contains(':') => return Err(EndpointError::Syntax(s.to_string())),
            None => host,
        };
        if host.is_empty() {
            return Err(EndpointError::EmptyHost(s.to_string()));
        }
        let port = match port.parse::<u16>() {
            Ok(p) if p > 0 => p,
            _ => return Err(EndpointError::Port { given: s.to_string(), port: port.to_string() }),
        };
        Ok(Endpoint { host: host.to_string(), port })
    }
}

impl fmt::Display for Endpoint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.host.contains(':') {
            write!(f, "udp:[{}]:{}", self.host, self.port)
        } else {
            write!(f, "udp:{}:{}", self.host, self.port)
        }
    }
}

/// Anything the bridge can write packets to (a UDP socket; a buffer in tests).
pub trait PacketSink {
    fn send_packet(&mut self, packet: &[u8]) -> std::io::Result<()>;
}

impl PacketSink for Vec<Vec<u8>> {
    fn send_packet(&mut self, packet: &[u8]) -> std::io::Result<()> {
        self.push(packet.to_vec());
        Ok(())
    }
}

/// A UDP socket sending to one address.
#[derive(Debug)]
pub struct UdpSink {
    socket: UdpSocket,
    pub target: SocketAddr,
}

impl UdpSink {
    /// Resolves the endpoint (the first address) and binds an ephemeral local port.
    pub fn open(endpoint: &Endpoint) -> Result<Self, EndpointError> {
        let given = endpoint.to_string();
        let target = (endpoint.host.as_str(), endpoint.port)
            .to_socket_addrs()
            .map_err(|e| EndpointError::Resolve { given: given.clone(), reason: e.to_string() })?
            .next()
            .ok_or_else(|| EndpointError::Resolve { given: given.clone(), reason: "no address".to_string() })?;
        let local: SocketAddr = if target.is_ipv4() { ([0, 0, 0, 0], 0).into() } else { ([0u16; 8], 0).into() };
        let socket = UdpSocket::bind(local)
            .map_err(|e| EndpointError::Socket { given: given.clone(), reason: e.to_string() })?;
        Ok(UdpSink { socket, target })
    }
}

impl PacketSink for UdpSink {
    fn send_packet(&mut self, packet: &[u8]) -> std::io::Result<()> {
        // Not connected: a receiver that is not (yet) listening makes no error, as for a
        // radio link; the packets are simply lost.
        self.socket.send_to(packet, self.target).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ep(s: &str) -> Result<Endpoint, EndpointError> {
        s.parse()
    }

    #[test]
    fn parses_hosts_and_ports() {
        assert_eq!(ep("udp:127.0.0.1:14540"), Ok(Endpoint { host: "127.0.0.1".into(), port: 14540 }));
        assert_eq!(ep("udp:localhost:14550"), Ok(Endpoint { host: "localhost".into(), port: 14550 }));
        assert_eq!(ep("udp:[::1]:14540"), Ok(Endpoint { host: "::1".into(), port: 14540 }));
        assert_eq!(ep("udp:[::1]:14540").map(|e| e.to_string()), Ok("udp:[::1]:14540".to_string()));
    }

    #[test]
    fn bad_endpoints_say_what() {
        assert!(matches!(ep("127.0.0.1"), Err(EndpointError::Syntax(_))));
        assert!(matches!(ep("tcp:127.0.0.1:5760"), Err(EndpointError::Scheme { scheme, .. }) if scheme == "tcp"));
        assert!(matches!(ep("udp:127.0.0.1"), Err(EndpointError::Syntax(_))));
        assert!(matches!(ep("udp::14540"), Err(EndpointError::EmptyHost(_))));
        assert!(matches!(ep("udp:host:0"), Err(EndpointError::Port { port, .. }) if port == "0"));
        assert!(matches!(ep("udp:host:70000"), Err(EndpointError::Port { .. })));
        assert!(matches!(ep("udp:host:abc"), Err(EndpointError::Port { .. })));
        assert!(matches!(ep("udp:::1:14540"), Err(EndpointError::Syntax(_))));
        let msg = ep("udp:host:abc").unwrap_err().to_string();
        assert!(msg.contains("udp:host:abc") && msg.contains("'abc'"), "{msg}");
    }

    #[test]
    fn sends_datagrams_to_a_local_listener() {
        let listener = UdpSocket::bind("127.0.0.1:0").expect("bind a local test socket");
        let port = listener.local_addr().expect("local address").port();
        let mut sink = UdpSink::open(&Endpoint { host: "127.0.0.1".into(), port }).expect("open");
        sink.send_packet(&[0xFD, 1, 2]).expect("send");
        let mut buf = [0u8; 16];
        let n = listener.recv(&mut buf).expect("receive");
        assert_eq!(&buf[..n], &[0xFD, 1, 2]);
    }
}
