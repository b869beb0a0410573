//! MAVLink 1 and 2 packets out of a byte stream (UDP datagrams or a serial link), the
//! reverse of [`framing`](super::framing):
//!
//! ```text
//! v2: 0xFD | len | incompat | compat | seq | sysid | compid | msgid (3, LE) | payload | crc (2) [| signature (13)]
//! v1: 0xFE | len | seq | sysid | compid | msgid (1) | payload | crc (2)
//! ```
//!
//! A packet is checked by its CRC, which covers the message's CRC_EXTRA: only the messages
//! this module knows ([`crc_extra`]) can be checked, so the others are passed over by their
//! length and counted, never returned. A bad CRC (a corrupt byte, a cut datagram or a false
//! start byte in the middle of another packet) is a warning, and the search for the next
//! start byte resumes one byte after the bad one: nothing is lost that a later start byte
//! can still frame, and nothing is invented. MAVLink 2 payloads arrive truncated (trailing
//! zeros dropped) and are zero-filled to their full length here.

use super::framing::{crc_accumulate, crc_x25};

/// The MAVLink 1 start byte.
pub const MAGIC_V1: u8 = 0xFE;
/// The MAVLink 2 start byte.
pub const MAGIC_V2: u8 = super::framing::MAGIC_V2;
/// MAVLink 2 incompat flag: the packet carries a 13-byte signature after its CRC.
const SIGNED: u8 = 0x01;
const SIGNATURE_LEN: usize = 13;

/// CRC_EXTRA and full payload length (extensions included) of the messages decoded here, as
/// pymavlink 2.4.50's common.xml defines them.
pub fn crc_extra(message_id: u32) -> Option<(u8, usize)> {
    match message_id {
        0 => Some((50, 9)),     // HEARTBEAT
        26 => Some((170, 24)),  // SCALED_IMU (with the temperature extension)
        105 => Some((93, 63)),  // HIGHRES_IMU (with the id extension)
        111 => Some((34, 18)),  // TIMESYNC (with the target_system/component extensions)
        331 => Some((91, 233)), // ODOMETRY (with its extensions)
        _ => None,
    }
}

/// One checked packet.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Packet {
    /// 1 or 2.
    pub version: u8,
    pub sequence: u8,
    pub system_id: u8,
    pub component_id: u8,
    pub message_id: u32,
    /// Zero-filled to the message's full length.
    pub payload: Vec<u8>,
}

/// What went wrong in the stream, with the stream offset (bytes pushed before it).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ParseWarning {
    #[error("MAVLink packet of message {message_id} at byte {offset} fails its CRC: skipped")]
    BadCrc { message_id: u32, offset: u64 },
    #[error("{bytes} bytes before byte {offset} are no MAVLink packet: skipped")]
    Garbage { bytes: usize, offset: u64 },
}

/// What [`MavParser::next_event`] yields.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ParseEvent {
    Packet(Packet),
    Warning(ParseWarning),
}

/// Counts of what the parser passed over.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ParseCounts {
    pub packets: usize,
    /// Well-framed packets of messages this parser does not decode (not CRC-checked).
    pub unknown: usize,
    pub bad_crc: usize,
    pub garbage_bytes: usize,
}

/// Feed bytes with [`push`](Self::push), take packets and warnings with
/// [`next_event`](Self::next_event).
#[derive(Clone, Debug, Default)]
pub struct MavParser {
    buffer: Vec<u8>,
    /// Stream offset of `buffer[0]`.
    offset: u64,
    /// Bytes skipped since the last packet, not yet reported.
    garbage: usize,
    counts: ParseCounts,
}

/// The frame at the start of a buffer.
enum Framed {
    /// Not enough bytes yet.
    Incomplete,
    /// A packet of `len` bytes; `None` for a message not decoded here.
    Packet(Option<Packet>, usize),
    BadCrc(u32),
}

impl MavParser {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn push(&mut self, bytes: &[u8]) {
        self.buffer.extend_from_slice(bytes);
    }

    pub fn counts(&self) -> ParseCounts {
        self.counts
    }

    /// The next packet or warning in the bytes pushed so far; `None` until more arrive.
    pub fn next_event(&mut self) -> Option<ParseEvent> {
        loop {
            let start = self.buffer.iter().position(|&b| b == MAGIC_V1 || b == MAGIC_V2);
            let Some(start) = start else {
                self.garbage += self.buffer.len();
                self.drain(self.buffer.len());
                return None;
            };
            if start > 0 {
                self.garbage += start;
                self.drain(start);
            }
            match frame_at(&self.buffer) {
                Framed::Incomplete => return None,
                Framed::BadCrc(message_id) => {
                    let offset = self.offset;
                    self.counts.bad_crc += 1;
                    self.drain(1);
                    return Some(ParseEvent::Warning(ParseWarning::BadCrc { message_id, offset }));
                }
                Framed::Packet(packet, len) => {
                    if let Some(w) = self.take_garbage() {
                        // Report the skipped bytes first; the packet waits in the buffer.
                        return Some(ParseEvent::Warning(w));
                    }
                    self.drain(len);
                    match packet {
                        Some(p) => {
                            self.counts.packets += 1;
                            return Some(ParseEvent::Packet(p));
                        }
                        None => self.counts.unknown += 1,
                    }
                }
            }
        }
    }

    fn take_garbage(&mut self) -> Option<ParseWarning> {
        if self.garbage == 0 {
            return None;
        }
        let bytes = std::mem::take(&mut self.garbage);
        self.counts.garbage_bytes += bytes;
        Some(ParseWarning::Garbage { bytes, offset: self.offset })
    }

    fn drain(&mut self, n: usize) {
        self.buffer.drain(..n);
        self.offset += n as u64;
    }
}

/// Frames the packet starting at `b[0]` (a start byte).
fn frame_at(b: &[u8]) -> Framed {
    let v2 = b[0] == MAGIC_V2;
    let header = if v2 { 10 } else { 6 };
    if b.len() < header {
        return Framed::Incomplete;
    }
    let len = usize::from(b[1]);
    let signed = v2 && b[2] & SIGNED != 0;
    let total = header + len + 2 + if signed { SIGNATURE_LEN } else { 0 };
    if b.len() < total {
        return Framed::Incomplete;
    }
    let (sequence, system_id, component_id, message_id) = if v2 {
        (b[4], b[5], b[6], u32::from_le_bytes([b[7], b[8], b[9], 0]))
    } else {
        (b[2], b[3], b[4], u32::from(b[5]))
    };
    let Some((extra, full_len)) = crc_extra(message_id) else {
        return Framed::Packet(None, total);
    };
    let crc = crc_accumulate(crc_x25(&b[1..header + len]), &[extra]);
    if crc.to_le_bytes() != [b[header + len], b[header + len + 1]] || len > full_len {
        return Framed::BadCrc(message_id);
    }
    let mut payload = b[header..header + len].to_vec();
    payload.resize(full_len, 0);
    let version = if v2 { 2 } else { 1 };
    Framed::Packet(Some(Packet { version, sequence, system_id, component_id, message_id, payload }), total)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::framing::frame_v2;

    fn heartbeat_v2(seq: u8) -> Vec<u8> {
        frame_v2(seq, 1, 1, 0, 50, &[0, 0, 0, 0, 2, 12, 81, 4, 3])
    }

    /// A MAVLink 1 HEARTBEAT as pymavlink 2.4.50 encodes it (`MAVLink(None, 1, 1)` with
    /// `WIRE_PROTOCOL_VERSION = "1.0"`, `heartbeat_encode(2, 12, 81, 0, 4, 3)`, seq 0).
    const HEARTBEAT_V1: [u8; 17] = [254, 9, 0, 1, 1, 0, 0, 0, 0, 0, 2, 12, 81, 4, 3, 129, 183];

    fn events(p: &mut MavParser) -> Vec<ParseEvent> {
        std::iter::from_fn(|| p.next_event()).collect()
    }

    #[test]
    fn packets_split_anywhere_come_out_whole_and_zero_filled() {
        let mut bytes = heartbeat_v2(0);
        bytes.extend(frame_v2(1, 1, 1, 105, 93, &[0u8; 63])); // truncated to one byte
        for split in 0..bytes.len() {
            let mut p = MavParser::new();
            p.push(&bytes[..split]);
            let mut got = events(&mut p);
            p.push(&bytes[split..]);
            got.extend(events(&mut p));
            assert_eq!(got.len(), 2, "split at {split}: {got:?}");
            let ParseEvent::Packet(imu) = &got[1] else { panic!("{got:?}") };
            assert_eq!((imu.message_id, imu.payload.len(), imu.sequence), (105, 63, 1));
        }
    }

    #[test]
    fn a_mavlink_1_packet_checks() {
        let mut p = MavParser::new();
        p.push(&HEARTBEAT_V1);
        let got = events(&mut p);
        let [ParseEvent::Packet(hb)] = got.as_slice() else { panic!("{got:?}") };
        assert_eq!((hb.version, hb.message_id, hb.payload[4]), (1, 0, 2));
    }

    #[test]
    fn a_corrupt_byte_costs_its_packet_and_the_next_one_is_found() {
        let mut bytes = heartbeat_v2(0);
        bytes[12] ^= 0x40;
        bytes.extend([1, 2, 3]);
        bytes.extend(heartbeat_v2(1));
        let mut p = MavParser::new();
        p.push(&bytes);
        let got = events(&mut p);
        assert!(matches!(got[0], ParseEvent::Warning(ParseWarning::BadCrc { message_id: 0, offset: 0 })), "{got:?}");
        assert!(matches!(got[1], ParseEvent::Warning(ParseWarning::Garbage { .. })), "{got:?}");
        assert!(matches!(&got[2], ParseEvent::Packet(hb) if hb.sequence == 1), "{got:?}");
        assert_eq!(got.len(), 3);
        assert_eq!(p.counts().packets, 1);
    }

    #[test]
    fn unknown_messages_are_counted_and_signed_packets_skip_their_signature() {
        let mut unknown = frame_v2(0, 1, 1, 30, 39, &[5; 28]); // ATTITUDE
        unknown[2] = SIGNED;
        unknown.extend([0xAA; SIGNATURE_LEN]);
        unknown.extend(heartbeat_v2(1));
        let mut p = MavParser::new();
        p.push(&unknown);
        let got = events(&mut p);
        assert!(matches!(got.as_slice(), [ParseEvent::Packet(hb)] if hb.sequence == 1), "{got:?}");
        assert_eq!(p.counts().unknown, 1);
    }

    proptest::proptest! {
        #[test]
        fn arbitrary_bytes_never_panic_and_every_packet_checks(
            bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..600),
            cut in 0usize..600,
        ) {
            let mut p = MavParser::new();
            let cut = cut.min(bytes.len());
            p.push(&bytes[..cut]);
            let mut got = events(&mut p);
            p.push(&bytes[cut..]);
            got.extend(events(&mut p));
            for e in got {
                if let ParseEvent::Packet(packet) = e {
                    let (_, len) = crc_extra(packet.message_id).expect("only known messages come out");
                    proptest::prop_assert_eq!(packet.payload.len(), len);
                }
            }
        }
    }
}
