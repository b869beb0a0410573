//! ROS bag v2.0 records: `header_len u32, header (fields), data_len u32, data`, where each
//! header field is `len u32, name=value`. Integers are little-endian.

use super::error::BagRecordError;
use eskf::Time;

pub const MAGIC: &[u8] = b"#ROSBAG V2.0\n";
pub const OP_MSG_DATA: u8 = 0x02;
pub const OP_BAG_HEADER: u8 = 0x03;
pub const OP_INDEX_DATA: u8 = 0x04;
pub const OP_CHUNK: u8 = 0x05;
pub const OP_CHUNK_INFO: u8 = 0x06;
pub const OP_CONNECTION: u8 = 0x07;
/// The bag header record is padded to this many header + data bytes so it can be rewritten.
pub const BAG_HEADER_LEN: usize = 4096;
/// Record headers larger than this are taken as corruption (real ones are a few KiB).
pub const MAX_HEADER_LEN: u32 = 16 << 20;

/// The fields of a record header.
#[derive(Debug, Default)]
pub struct Fields(pub Vec<(String, Vec<u8>)>);

impl Fields {
    /// Parses a record header.
    pub fn parse(mut b: &[u8]) -> Result<Fields, BagRecordError> {
        let mut v = Vec::new();
        while !b.is_empty() {
            if b.len() < 4 {
                return Err(BagRecordError::FieldLengthCutShort);
            }
            let n = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
            b = &b[4..];
            if n > b.len() {
                return Err(BagRecordError::FieldTooLong { len: n, left: b.len() });
            }
            let (f, rest) = b.split_at(n);
            b = rest;
            let eq = f.iter().position(|&c| c == b'=').ok_or(BagRecordError::FieldWithoutEquals)?;
            let name = String::from_utf8_lossy(&f[..eq]).into_owned();
            v.push((name, f[eq + 1..].to_vec()));
        }
        Ok(Fields(v))
    }

    /// The value of the field `name`.
    pub fn get(&self, name: &str) -> Result<&[u8], BagRecordError> {
        self.0
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
            .ok_or_else(|| BagRecordError::MissingField { name: name.into() })
    }

    fn fixed<const N: usize>(&self, name: &str) -> Result<[u8; N], BagRecordError> {
        let v = self.get(name)?;
        v.try_into().map_err(|_| BagRecordError::FieldSize { name: name.into(), len: v.len(), expected: N })
    }

    /// The record's op code.
    pub fn op(&self) -> Result<u8, BagRecordError> {
        Ok(self.fixed::<1>("op")?[0])
    }
    /// A `uint32` field.
    pub fn u32(&self, name: &str) -> Result<u32, BagRecordError> {
        Ok(u32::from_le_bytes(self.fixed(name)?))
    }
    /// A `uint64` field.
    pub fn u64(&self, name: &str) -> Result<u64, BagRecordError> {
        Ok(u64::from_le_bytes(self.fixed(name)?))
    }
    /// A time field (u32 sec, u32 nsec).
    pub fn time(&self, name: &str) -> Result<Time, BagRecordError> {
        let b: [u8; 8] = self.fixed(name)?;
        let sec = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64;
        let nsec = u32::from_le_bytes([b[4], b[5], b[6], b[7]]) as i64;
        Ok(Time(sec * 1_000_000_000 + nsec))
    }
    /// A text field.
    pub fn string(&self, name: &str) -> Result<String, BagRecordError> {
        String::from_utf8(self.get(name)?.to_vec()).map_err(|_| BagRecordError::FieldNotUtf8 { name: name.into() })
    }
}

pub fn time_bytes(t: Time) -> [u8; 8] {
    let sec = t.0.div_euclid(1_000_000_000).clamp(0, u32::MAX as i64) as u32;
    let nsec = t.0.rem_euclid(1_000_000_000) as u32;
    let mut b = [0u8; 8];
    b[..4].copy_from_slice(&sec.to_le_bytes());
    b[4..].copy_from_slice(&nsec.to_le_bytes());
    b
}

/// Encodes header fields.
pub fn encode_fields(fields: &[(&str, &[u8])]) -> Vec<u8> {
    let mut out = Vec::new();
    for (n, v) in fields {
        out.extend_from_slice(&((n.len() + 1 + v.len()) as u32).to_le_bytes());
        out.extend_from_slice(n.as_bytes());
        out.push(b'=');
        out.extend_from_slice(v);
    }
    out
}

/// Appends one record.
pub fn push_record(out: &mut Vec<u8>, header: &[u8], data: &[u8]) {
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header);
    out.extend_from_slice(&(data.len() as u32).to_le_bytes());
    out.extend_from_slice(data);
}

/// Splits one record off an in-memory buffer (a chunk's content): (header, data, total length).
pub fn split_record(b: &[u8]) -> Result<(&[u8], &[u8], usize), BagRecordError> {
    let rd = |at: usize| -> Result<usize, BagRecordError> {
        b.get(at..at + 4)
            .map(|s| u32::from_le_bytes([s[0], s[1], s[2], s[3]]) as usize)
            .ok_or(BagRecordError::LengthCutShort)
    };
    let hl = rd(0)?;
    let h = b.get(4..4 + hl).ok_or(BagRecordError::HeaderCutShort { len: hl })?;
    let dl = rd(4 + hl)?;
    let d = b.get(8 + hl..8 + hl + dl).ok_or(BagRecordError::DataCutShort { len: dl })?;
    Ok((h, d, 8 + hl + dl))
}
