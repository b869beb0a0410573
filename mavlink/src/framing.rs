//! MAVLink 2 framing (<https://mavlink.io/en/guide/serialization.html>):
//!
//! ```text
//! 0xFD | len | incompat_flags | compat_flags | seq | sysid | compid | msgid (3 bytes, LE) | payload (len) | crc (2 bytes, LE)
//! ```
//!
//! The CRC is CRC-16/MCRF4XX (the X.25 CRC MAVLink uses) over every byte after the magic,
//! then over the message's CRC_EXTRA byte, which makes a receiver with a different message
//! definition reject the packet. Trailing zero bytes of the payload are not sent (MAVLink 2
//! payload truncation; the receiver fills them with zeros), but at least one byte is.
//! No signing: incompat_flags is 0.

/// The MAVLink 2 start-of-frame byte.
pub const MAGIC_V2: u8 = 0xFD;
/// Bytes before the payload.
pub const HEADER_LEN: usize = 10;
/// Bytes after the payload (the CRC).
pub const CRC_LEN: usize = 2;

/// Accumulates `bytes` into the CRC-16/MCRF4XX `crc` (start from 0xFFFF), as MAVLink's
/// `crc_accumulate`.
pub fn crc_accumulate(mut crc: u16, bytes: &[u8]) -> u16 {
    for &b in bytes {
        let mut tmp = b ^ (crc & 0xFF) as u8;
        tmp ^= tmp << 4;
        let tmp = u16::from(tmp);
        crc = (crc >> 8) ^ (tmp << 8) ^ (tmp << 3) ^ (tmp >> 4);
    }
    crc
}

/// CRC-16/MCRF4XX of `bytes` (polynomial 0x1021 reflected, initial 0xFFFF, no final xor).
pub fn crc_x25(bytes: &[u8]) -> u16 {
    crc_accumulate(0xFFFF, bytes)
}

/// What framing needs of a message: its id, its CRC_EXTRA and its full (untruncated) payload
/// in wire order.
pub trait MavMessage {
    const ID: u32;
    const CRC_EXTRA: u8;
    fn payload(&self) -> Vec<u8>;
}

/// Frames messages from one component: its system and component ids and the packet sequence
/// number, which counts every packet the component sends (wrapping at 256).
#[derive(Clone, Debug)]
pub struct Framer {
    pub system_id: u8,
    pub component_id: u8,
    seq: u8,
}

impl Framer {
    pub fn new(system_id: u8, component_id: u8) -> Self {
        Framer { system_id, component_id, seq: 0 }
    }

    /// The sequence number the next packet gets.
    pub fn next_seq(&self) -> u8 {
        self.seq
    }

    /// One MAVLink 2 packet of `msg`.
    pub fn frame<M: MavMessage>(&mut self, msg: &M) -> Vec<u8> {
        let payload = msg.payload();
        let packet = frame_v2(self.seq, self.system_id, self.component_id, M::ID, M::CRC_EXTRA, &payload);
        self.seq = self.seq.wrapping_add(1);
        packet
    }
}

/// One MAVLink 2 packet: header, the truncated payload, CRC.
///
/// # Panics
/// If `payload` is longer than 255 bytes or `msgid` does not fit 24 bits: both are fixed by
/// the message definitions, not by input.
pub fn frame_v2(seq: u8, sysid: u8, compid: u8, msgid: u32, crc_extra: u8, payload: &[u8]) -> Vec<u8> {
    assert!(payload.len() <= 255, "a MAVLink 2 payload has at most 255 bytes");
    assert!(msgid < 1 << 24, "a MAVLink 2 message id has 24 bits");
    let mut len = payload.len();
    while len > 1 && payload[len - 1] == 0 {
        len -= 1;
    }
    let id = msgid.to_le_bytes();
    let mut out = Vec::with_capacity(HEADER_LEN + len + CRC_LEN);
    out.extend_from_slice(&[MAGIC_V2, len as u8, 0, 0, seq, sysid, compid, id[0], id[1], id[2]]);
    out.extend_from_slice(&payload[..len]);
    let crc = crc_accumulate(crc_x25(&out[1..]), &[crc_extra]);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_check_value() {
        // The catalogued check value of CRC-16/MCRF4XX (reveng's CRC catalogue).
        assert_eq!(crc_x25(b"123456789"), 0x6F91);
        assert_eq!(crc_x25(b""), 0xFFFF);
    }

    #[test]
    fn trailing_zeros_are_truncated_but_one_byte_stays() {
        let p = frame_v2(0, 1, 1, 0, 50, &[7, 0, 3, 0, 0]);
        assert_eq!(p[1], 3);
        assert_eq!(&p[HEADER_LEN..HEADER_LEN + 3], &[7, 0, 3]);
        assert_eq!(p.len(), HEADER_LEN + 3 + CRC_LEN);
        let p = frame_v2(0, 1, 1, 0, 50, &[0, 0, 0]);
        assert_eq!(p[1], 1);
        assert_eq!(p.len(), HEADER_LEN + 1 + CRC_LEN);
    }

    #[test]
    fn header_fields_and_sequence() {
        struct Empty;
        impl MavMessage for Empty {
            const ID: u32 = 0x01_02_03;
            const CRC_EXTRA: u8 = 9;
            fn payload(&self) -> Vec<u8> {
                vec![1]
            }
        }
        let mut f = Framer::new(42, 197);
        let a = f.frame(&Empty);
        let b = f.frame(&Empty);
        assert_eq!(&a[..HEADER_LEN], &[0xFD, 1, 0, 0, 0, 42, 197, 3, 2, 1]);
        assert_eq!(b[4], 1);
        let crc = crc_accumulate(crc_x25(&a[1..HEADER_LEN + 1]), &[9]);
        assert_eq!(&a[HEADER_LEN + 1..], &crc.to_le_bytes());
        for _ in 0..254 {
            f.frame(&Empty);
        }
        assert_eq!(f.next_seq(), 0, "the sequence wraps at 256");
    }
}
