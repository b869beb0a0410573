//! One packet of the mmWave SDK 3.x out-of-box demo's data port: the 40-byte frame header,
//! the TLV items, and the checks that decide whether a packet is whole.
//!
//! All fields are little-endian. Offsets in [`FrameError`] count from the first byte of the
//! packet's magic word.

/// The sync word that starts every packet (`{0x0102, 0x0304, 0x0506, 0x0708}` as u16 LE).
/// The data port's baud rate in the out-of-box demo (SDK 3.x). Its CLI port runs at
/// [`CLI_BAUD`](super::CLI_BAUD). On an AWR1843BOOST or IWR6843ISK the XDS110 shows the two
/// ports as /dev/ttyACM0 (CLI) and /dev/ttyACM1 (data); on an IWR6843AOPEVM the CP2105 as
/// /dev/ttyUSB0 and /dev/ttyUSB1.
pub const DATA_BAUD: u32 = 921_600;
pub const MAGIC: [u8; 8] = [0x02, 0x01, 0x04, 0x03, 0x06, 0x05, 0x08, 0x07];
/// Magic word and eight u32 fields.
pub const HEADER_LEN: usize = 40;
/// TLV type and length, u32 each.
pub const TLV_HEADER_LEN: usize = 8;
/// The demo pads every packet to a multiple of this many bytes.
pub const PACKET_ALIGN: u32 = 32;
/// x, y, z, velocity as f32.
pub const POINT_LEN: usize = 16;
/// snr, noise as i16.
pub const SIDE_INFO_LEN: usize = 4;
/// Default cap on `totalPacketLen`: 128 KiB, over a second of a 921600-baud port.
pub const DEFAULT_MAX_PACKET_LEN: u32 = 1 << 17;

/// TLV types of the SDK 3.x out-of-box demo (`MmwDemo_output_message_type`).
pub mod tlv {
    pub const DETECTED_POINTS: u32 = 1;
    pub const RANGE_PROFILE: u32 = 2;
    pub const NOISE_PROFILE: u32 = 3;
    pub const AZIMUTH_STATIC_HEAT_MAP: u32 = 4;
    pub const RANGE_DOPPLER_HEAT_MAP: u32 = 5;
    pub const STATS: u32 = 6;
    pub const DETECTED_POINTS_SIDE_INFO: u32 = 7;
    pub const AZIMUTH_ELEVATION_STATIC_HEAT_MAP: u32 = 8;
    pub const TEMPERATURE_STATS: u32 = 9;
}

/// The frame header after the magic word (`MmwDemo_output_message_header`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FrameHeader {
    /// SDK version: major << 24 | minor << 16 | bugfix << 8 | build.
    pub version: u32,
    /// Bytes of the packet from the magic word on, padding included.
    pub total_packet_len: u32,
    /// Device, e.g. 0xA1843 or 0xA6843.
    pub platform: u32,
    /// Counts frames since the device booted (not reset by sensorStop / sensorStart).
    pub frame_number: u32,
    /// CPU cycle counter when the packet was made (device clock, wraps).
    pub time_cpu_cycles: u32,
    pub num_detected_obj: u32,
    pub num_tlvs: u32,
    /// 0 unless the advanced frame configuration has sub-frames.
    pub sub_frame_number: u32,
}

impl FrameHeader {
    /// (major, minor, bugfix, build) of the SDK that sent the packet.
    pub fn sdk(&self) -> (u8, u8, u8, u8) {
        let [build, bugfix, minor, major] = self.version.to_le_bytes();
        (major, minor, bugfix, build)
    }
}

/// One detected point in TI's sensor axes (`DPIF_PointCloudCartesian`): x to the right, y along
/// the boresight, z up, metres; `velocity` radial, m/s, positive when the point recedes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TiPoint {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub velocity: f32,
}

/// Per-point side information (`DPIF_PointCloudSideInfo`), both in units of 0.1 dB.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SideInfo {
    pub snr: i16,
    pub noise: i16,
}

impl SideInfo {
    pub fn snr_db(&self) -> f64 {
        self.snr as f64 / 10.0
    }
}

/// A TLV the parser skipped by its length (profiles, heat maps, stats, unknown types).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SkippedTlv {
    pub tlv_type: u32,
    /// Offset of its TLV header in the packet.
    pub at: u32,
    /// Payload bytes.
    pub len: u32,
}

/// A whole, checked packet.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub header: FrameHeader,
    /// The detected points, in the order sent; empty when the packet has no points TLV.
    pub points: Vec<TiPoint>,
    /// One per point when the packet has the side-info TLV.
    pub side_info: Option<Vec<SideInfo>>,
    /// Whether the packet carried a detected-points TLV (the demo omits it when there are no
    /// points, and always when `guiMonitor` disables it).
    pub has_point_list: bool,
    pub skipped: Vec<SkippedTlv>,
}

impl Frame {
    /// Bytes from the magic word to the end of the last TLV (the rest is padding).
    pub fn tlv_end(&self) -> usize {
        let n = self.header.num_detected_obj as usize;
        let points = if self.has_point_list { TLV_HEADER_LEN + n * POINT_LEN } else { 0 };
        let side = if self.side_info.is_some() { TLV_HEADER_LEN + n * SIDE_INFO_LEN } else { 0 };
        let skipped: usize = self.skipped.iter().map(|t| TLV_HEADER_LEN + t.len as usize).sum();
        HEADER_LEN + points + side + skipped
    }
}

/// Why a packet is not taken. Offsets (`at`) are from the packet's first byte.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FrameError {
    #[error("does not start with the magic word")]
    NoMagic,
    #[error("only {have} of the {need} bytes needed")]
    Truncated { have: usize, need: usize },
    #[error(
        "mmWave SDK {}.{}.{} (version 0x{version:08x}): only the SDK 3.x output format is read \
         (SDK 2.x sends Q-format points with Doppler indices)",
        version >> 24, (version >> 16) & 0xff, (version >> 8) & 0xff
    )]
    UnsupportedSdk { version: u32 },
    #[error("totalPacketLen {len} cannot hold the header and numTLVs TLV headers ({min} bytes)")]
    PacketTooShort { len: u32, min: u64 },
    #[error("totalPacketLen {len} is above the {max}-byte cap")]
    PacketTooLong { len: u32, max: u32 },
    #[error("totalPacketLen {len} is not padded to a multiple of 32")]
    NotPadded { len: u32 },
    #[error("TLV {index} at byte {at}: type 0 is not a TLV type")]
    BadTlvType { index: u32, at: u32 },
    #[error("TLV {index} (type {tlv_type}) at byte {at}: {len} payload bytes run past the packet's {packet_len}")]
    TlvOverrun { index: u32, tlv_type: u32, at: u32, len: u32, packet_len: u32 },
    #[error("TLV {index} at byte {at}: its header runs past the packet's {packet_len} bytes")]
    TlvHeaderOverrun { index: u32, at: u32, packet_len: u32 },
    #[error("TLV type {tlv_type} appears twice (second at byte {at})")]
    DuplicateTlv { tlv_type: u32, at: u32 },
    #[error(
        "TLV type {tlv_type} at byte {at} has {len} bytes, but numDetectedObj {num_detected_obj} \
         needs {expected}"
    )]
    PointCountMismatch { tlv_type: u32, at: u32, len: u32, num_detected_obj: u32, expected: u64 },
    #[error("side information without a detected-points TLV")]
    SideInfoWithoutPoints,
    #[error("{unused} bytes after the last TLV: more than padding (numTLVs too small?)")]
    TrailingBytes { unused: u32 },
    #[error("cut short after {len} bytes: the next magic word begins there")]
    CutShort { len: usize },
    #[error("the stream ended after {have} bytes of it")]
    StreamEnded { have: usize },
}

pub(crate) fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_bits(u32_at(b, at))
}

fn i16_at(b: &[u8], at: usize) -> i16 {
    i16::from_le_bytes([b[at], b[at + 1]])
}

/// Parses and checks the header of the packet that starts `bytes`.
pub fn parse_header(bytes: &[u8], max_packet_len: u32) -> Result<FrameHeader, FrameError> {
    let n = bytes.len().min(MAGIC.len());
    if bytes[..n] != MAGIC[..n] {
        return Err(FrameError::NoMagic);
    }
    if bytes.len() < HEADER_LEN {
        return Err(FrameError::Truncated { have: bytes.len(), need: HEADER_LEN });
    }
    let f = |i: usize| u32_at(bytes, 8 + 4 * i);
    let h = FrameHeader {
        version: f(0),
        total_packet_len: f(1),
        platform: f(2),
        frame_number: f(3),
        time_cpu_cycles: f(4),
        num_detected_obj: f(5),
        num_tlvs: f(6),
        sub_frame_number: f(7),
    };
    check_header(&h, max_packet_len)?;
    Ok(h)
}

fn check_header(h: &FrameHeader, max_packet_len: u32) -> Result<(), FrameError> {
    if h.sdk().0 != 3 {
        return Err(FrameError::UnsupportedSdk { version: h.version });
    }
    let len = h.total_packet_len;
    let min = HEADER_LEN as u64 + TLV_HEADER_LEN as u64 * h.num_tlvs as u64;
    if (len as u64) < min {
        return Err(FrameError::PacketTooShort { len, min });
    }
    if len > max_packet_len {
        return Err(FrameError::PacketTooLong { len, max: max_packet_len });
    }
    if !len.is_multiple_of(PACKET_ALIGN) {
        return Err(FrameError::NotPadded { len });
    }
    Ok(())
}

/// Parses and checks the whole packet that starts `bytes` (which may run on past its end).
pub fn parse_frame(bytes: &[u8], max_packet_len: u32) -> Result<Frame, FrameError> {
    let header = parse_header(bytes, max_packet_len)?;
    let len = header.total_packet_len as usize;
    if bytes.len() < len {
        return Err(FrameError::Truncated { have: bytes.len(), need: len });
    }
    let mut body = Body::new(header, &bytes[..len]);
    for index in 0..header.num_tlvs {
        body.tlv(index)?;
    }
    body.finish()
}

/// The TLV walk over one packet.
struct Body<'a> {
    b: &'a [u8],
    pos: usize,
    frame: Frame,
}

impl<'a> Body<'a> {
    fn new(header: FrameHeader, b: &'a [u8]) -> Self {
        let frame = Frame { header, points: Vec::new(), side_info: None, has_point_list: false, skipped: Vec::new() };
        Body { b, pos: HEADER_LEN, frame }
    }

    fn packet_len(&self) -> u32 {
        self.b.len() as u32
    }

    fn tlv(&mut self, index: u32) -> Result<(), FrameError> {
        let at = self.pos;
        let packet_len = self.packet_len();
        if at + TLV_HEADER_LEN > self.b.len() {
            return Err(FrameError::TlvHeaderOverrun { index, at: at as u32, packet_len });
        }
        let (tlv_type, len) = (u32_at(self.b, at), u32_at(self.b, at + 4));
        if tlv_type == 0 {
            return Err(FrameError::BadTlvType { index, at: at as u32 });
        }
        let start = at + TLV_HEADER_LEN;
        if len as usize > self.b.len() - start {
            return Err(FrameError::TlvOverrun { index, tlv_type, at: at as u32, len, packet_len });
        }
        let payload = &self.b[start..start + len as usize];
        match tlv_type {
            tlv::DETECTED_POINTS => self.points(at, payload)?,
            tlv::DETECTED_POINTS_SIDE_INFO => self.side_info(at, payload)?,
            _ => self.frame.skipped.push(SkippedTlv { tlv_type, at: at as u32, len }),
        }
        self.pos = start + len as usize;
        Ok(())
    }

    /// The payload must hold exactly numDetectedObj items of `item` bytes.
    fn check_count(&self, tlv_type: u32, at: usize, payload: &[u8], item: usize) -> Result<(), FrameError> {
        let n = self.frame.header.num_detected_obj;
        let expected = n as u64 * item as u64;
        if payload.len() as u64 != expected {
            let len = payload.len() as u32;
            return Err(FrameError::PointCountMismatch { tlv_type, at: at as u32, len, num_detected_obj: n, expected });
        }
        Ok(())
    }

    fn points(&mut self, at: usize, payload: &[u8]) -> Result<(), FrameError> {
        if self.frame.has_point_list {
            return Err(FrameError::DuplicateTlv { tlv_type: tlv::DETECTED_POINTS, at: at as u32 });
        }
        self.check_count(tlv::DETECTED_POINTS, at, payload, POINT_LEN)?;
        self.frame.points = payload
            .chunks_exact(POINT_LEN)
            .map(|c| TiPoint { x: f32_at(c, 0), y: f32_at(c, 4), z: f32_at(c, 8), velocity: f32_at(c, 12) })
            .collect();
        self.frame.has_point_list = true;
        Ok(())
    }

    fn side_info(&mut self, at: usize, payload: &[u8]) -> Result<(), FrameError> {
        if self.frame.side_info.is_some() {
            return Err(FrameError::DuplicateTlv { tlv_type: tlv::DETECTED_POINTS_SIDE_INFO, at: at as u32 });
        }
        self.check_count(tlv::DETECTED_POINTS_SIDE_INFO, at, payload, SIDE_INFO_LEN)?;
        let v = payload.chunks_exact(SIDE_INFO_LEN).map(|c| SideInfo { snr: i16_at(c, 0), noise: i16_at(c, 2) });
        self.frame.side_info = Some(v.collect());
        Ok(())
    }

    fn finish(self) -> Result<Frame, FrameError> {
        let unused = (self.b.len() - self.pos) as u32;
        if unused >= PACKET_ALIGN {
            return Err(FrameError::TrailingBytes { unused });
        }
        if self.frame.side_info.is_some() && !self.frame.has_point_list {
            return Err(FrameError::SideInfoWithoutPoints);
        }
        Ok(self.frame)
    }
}
