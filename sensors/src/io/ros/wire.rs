//! The two wire formats of ROS messages: ROS 1 serialization (little-endian, packed) and
//! CDR as used by ROS 2 (aligned to each primitive's size, either endianness).

use eskf::Time;

/// Why a message payload cannot be decoded: what is wrong and at which byte of the payload.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// A read runs past the end of the payload.
    #[error("message ends at byte {len} but {needed} more bytes are needed at byte {at}")]
    Truncated {
        /// The payload's length, bytes.
        len: usize,
        /// Bytes the read needs.
        needed: usize,
        /// Where the read starts.
        at: usize,
    },
    /// A sequence length larger than the bytes left could hold (a corrupt length).
    #[error("sequence length {count} at byte {at} exceeds the {left} bytes left")]
    SequenceTooLong {
        /// The length read.
        count: usize,
        /// Where the length is.
        at: usize,
        /// Bytes left after it.
        left: usize,
    },
    /// A CDR string whose last byte is not the NUL terminator.
    #[error("CDR string at byte {at} without NUL terminator")]
    UnterminatedString {
        /// Where the string's bytes start.
        at: usize,
    },
    /// A string that is not UTF-8.
    #[error("string at byte {at} is not UTF-8")]
    NotUtf8 {
        /// Where the string's bytes start.
        at: usize,
    },
    /// A time stamp's nanoseconds of a second or more.
    #[error("stamp nanoseconds {nsec} out of range")]
    StampNanoseconds {
        /// The nanoseconds read.
        nsec: i64,
    },
    /// A CDR payload too short for its 4-byte encapsulation header.
    #[error("CDR payload of {len} bytes has no encapsulation header")]
    NoEncapsulation {
        /// The payload's length, bytes.
        len: usize,
    },
    /// A CDR representation other than plain big- or little-endian CDR.
    #[error("unsupported CDR representation {id:02x?}")]
    UnsupportedRepresentation {
        /// The representation id (the encapsulation header's first two bytes).
        id: [u8; 2],
    },
}

/// Which serialization, which also decides the std_msgs/Header layout
/// (ROS 1: seq, stamp{u32 sec, u32 nsec}, frame_id; ROS 2: stamp{i32 sec, u32 nanosec}, frame_id).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dialect {
    Ros1,
    Cdr { big_endian: bool },
}

/// Reads primitives from a message payload; every read is bounds-checked.
pub struct Decoder<'a> {
    buf: &'a [u8],
    pos: usize,
    /// Where CDR alignment counts from (after the 4-byte encapsulation header).
    origin: usize,
    pub dialect: Dialect,
}

impl<'a> Decoder<'a> {
    pub fn new(buf: &'a [u8], origin: usize, dialect: Dialect) -> Self {
        Decoder { buf, pos: origin, origin, dialect }
    }

    fn align(&mut self, n: usize) {
        if matches!(self.dialect, Dialect::Cdr { .. }) {
            let rel = self.pos - self.origin;
            self.pos += (n - rel % n) % n;
        }
    }

    /// The next `n` bytes.
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], WireError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len()).ok_or(WireError::Truncated {
            len: self.buf.len(),
            needed: n,
            at: self.pos,
        })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], WireError> {
        self.align(N);
        let mut a = [0u8; N];
        a.copy_from_slice(self.bytes(N)?);
        if matches!(self.dialect, Dialect::Cdr { big_endian: true }) {
            a.reverse();
        }
        Ok(a)
    }

    /// A `uint8`.
    pub fn u8(&mut self) -> Result<u8, WireError> {
        Ok(self.bytes(1)?[0])
    }
    /// A `bool` (one byte, non-zero is true).
    pub fn bool(&mut self) -> Result<bool, WireError> {
        Ok(self.u8()? != 0)
    }
    /// A `uint32`.
    pub fn u32(&mut self) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.fixed()?))
    }
    /// An `int32`.
    pub fn i32(&mut self) -> Result<i32, WireError> {
        Ok(i32::from_le_bytes(self.fixed()?))
    }
    /// A `float64`.
    pub fn f64(&mut self) -> Result<f64, WireError> {
        Ok(f64::from_le_bytes(self.fixed()?))
    }

    /// A sequence length, checked against the bytes left so a corrupt length cannot make us
    /// allocate gigabytes.
    pub fn len(&mut self, min_elem_size: usize) -> Result<usize, WireError> {
        let n = self.u32()? as usize;
        let left = self.buf.len() - self.pos;
        if n.saturating_mul(min_elem_size.max(1)) > left {
            return Err(WireError::SequenceTooLong { count: n, at: self.pos - 4, left });
        }
        Ok(n)
    }

    /// A `string`: its length, then its bytes (with the NUL terminator in CDR).
    pub fn string(&mut self) -> Result<String, WireError> {
        let n = self.len(1)?;
        let at = self.pos;
        let mut b = self.bytes(n)?;
        // CDR strings carry their NUL terminator in the length; ROS 1 strings do not.
        if matches!(self.dialect, Dialect::Cdr { .. }) {
            match b.split_last() {
                Some((0, rest)) => b = rest,
                _ => return Err(WireError::UnterminatedString { at }),
            }
        }
        String::from_utf8(b.to_vec()).map_err(|_| WireError::NotUtf8 { at })
    }

    /// builtin time: ROS 1 (u32 sec, u32 nsec), ROS 2 (i32 sec, u32 nanosec).
    pub fn time(&mut self) -> Result<Time, WireError> {
        let sec = match self.dialect {
            Dialect::Ros1 => self.u32()? as i64,
            Dialect::Cdr { .. } => self.i32()? as i64,
        };
        let nsec = self.u32()? as i64;
        if nsec >= 1_000_000_000 {
            return Err(WireError::StampNanoseconds { nsec });
        }
        Ok(Time(sec * 1_000_000_000 + nsec))
    }
}

/// Writes primitives; the counterpart of [`Decoder`] (CDR always little-endian).
pub struct Encoder {
    pub buf: Vec<u8>,
    origin: usize,
    pub dialect: Dialect,
}

impl Encoder {
    pub fn new(dialect: Dialect) -> Self {
        match dialect {
            Dialect::Ros1 => Encoder { buf: Vec::new(), origin: 0, dialect },
            // Encapsulation header: CDR little-endian, no options.
            Dialect::Cdr { .. } => {
                Encoder { buf: vec![0, 1, 0, 0], origin: 4, dialect: Dialect::Cdr { big_endian: false } }
            }
        }
    }

    fn align(&mut self, n: usize) {
        if matches!(self.dialect, Dialect::Cdr { .. }) {
            while !(self.buf.len() - self.origin).is_multiple_of(n) {
                self.buf.push(0);
            }
        }
    }

    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    pub fn bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    pub fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn i32(&mut self, v: i32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f64(&mut self, v: f64) {
        self.align(8);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    pub fn bytes(&mut self, b: &[u8]) {
        self.u32(b.len() as u32);
        self.buf.extend_from_slice(b);
    }
    pub fn string(&mut self, s: &str) {
        match self.dialect {
            Dialect::Ros1 => self.bytes(s.as_bytes()),
            Dialect::Cdr { .. } => {
                self.u32(s.len() as u32 + 1);
                self.buf.extend_from_slice(s.as_bytes());
                self.buf.push(0);
            }
        }
    }
    /// Times before the epoch or past 2106 (ROS 1) are clamped: neither format holds them.
    pub fn time(&mut self, t: Time) {
        let sec = t.0.div_euclid(1_000_000_000);
        let nsec = t.0.rem_euclid(1_000_000_000) as u32;
        match self.dialect {
            Dialect::Ros1 => self.u32(sec.clamp(0, u32::MAX as i64) as u32),
            Dialect::Cdr { .. } => self.i32(sec.clamp(i32::MIN as i64, i32::MAX as i64) as i32),
        }
        self.u32(nsec);
    }
}
