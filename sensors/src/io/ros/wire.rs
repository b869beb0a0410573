//! The two wire formats of ROS messages: ROS 1 serialization (little-endian, packed) and
//! CDR as used by ROS 2 (aligned to each primitive's size, either endianness).

use eskf::Time;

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

    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len()).ok_or_else(|| {
            format!("message ends at byte {} but {} more bytes are needed at byte {}", self.buf.len(), n, self.pos)
        })?;
        let s = &self.buf[self.pos..end];
        self.pos = end;
        Ok(s)
    }

    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], String> {
        self.align(N);
        let mut a = [0u8; N];
        a.copy_from_slice(self.bytes(N)?);
        if matches!(self.dialect, Dialect::Cdr { big_endian: true }) {
            a.reverse();
        }
        Ok(a)
    }

    pub fn u8(&mut self) -> Result<u8, String> {
        Ok(self.bytes(1)?[0])
    }
    pub fn bool(&mut self) -> Result<bool, String> {
        Ok(self.u8()? != 0)
    }
    pub fn u32(&mut self) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.fixed()?))
    }
    pub fn i32(&mut self) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.fixed()?))
    }
    pub fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.fixed()?))
    }

    /// A sequence length, checked against the bytes left so a corrupt length cannot make us
    /// allocate gigabytes.
    pub fn len(&mut self, min_elem_size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        let left = self.buf.len() - self.pos;
        if n.saturating_mul(min_elem_size.max(1)) > left {
            return Err(format!("sequence length {n} at byte {} exceeds the {left} bytes left", self.pos - 4));
        }
        Ok(n)
    }

    pub fn string(&mut self) -> Result<String, String> {
        let n = self.len(1)?;
        let mut b = self.bytes(n)?;
        // CDR strings carry their NUL terminator in the length; ROS 1 strings do not.
        if matches!(self.dialect, Dialect::Cdr { .. }) {
            match b.split_last() {
                Some((0, rest)) => b = rest,
                _ => return Err("CDR string without NUL terminator".into()),
            }
        }
        String::from_utf8(b.to_vec()).map_err(|_| "string is not UTF-8".to_string())
    }

    /// builtin time: ROS 1 (u32 sec, u32 nsec), ROS 2 (i32 sec, u32 nanosec).
    pub fn time(&mut self) -> Result<Time, String> {
        let sec = match self.dialect {
            Dialect::Ros1 => self.u32()? as i64,
            Dialect::Cdr { .. } => self.i32()? as i64,
        };
        let nsec = self.u32()? as i64;
        if nsec >= 1_000_000_000 {
            return Err(format!("stamp nanoseconds {nsec} out of range"));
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
