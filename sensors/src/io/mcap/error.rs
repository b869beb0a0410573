//! Why an MCAP file cannot be read or written. The reader adds the file and the byte offset of
//! the record ([`ReadError`](crate::io::ReadError)); errors inside a chunk also say where in
//! the decompressed chunk.

/// What is wrong with an MCAP file (or what cannot be written into one).
#[derive(Debug, thiserror::Error)]
pub enum McapError {
    /// The file does not start with the MCAP magic.
    #[error("not an MCAP file (bad magic)")]
    BadMagic,
    /// The bytes after the Footer are not the MCAP magic.
    #[error("bad magic after the footer")]
    BadEndMagic,
    /// The first record is not a Header.
    #[error("the first record has opcode {opcode:#04x}, not a Header")]
    NoHeader {
        /// The opcode found.
        opcode: u8,
    },
    /// The file ends inside a record's opcode and length.
    #[error("the file ends inside a record's opcode and length ({left} bytes left)")]
    PrefixCutShort {
        /// Bytes left in the file.
        left: u64,
    },
    /// A record longer than what is left of the file.
    #[error("{record} record of {len} bytes runs past the end of the file ({left} bytes left)")]
    PastEnd {
        /// The record's name.
        record: &'static str,
        /// Its length, bytes.
        len: u64,
        /// Bytes left in the file.
        left: u64,
    },
    /// The file ends inside the magic after the Footer.
    #[error("the file ends inside the magic after the footer ({left} of 8 bytes)")]
    EndMagicCutShort {
        /// Bytes left in the file.
        left: u64,
    },
    /// The file ends without a Footer (e.g. a recording that was killed).
    #[error("the file ends without a Footer")]
    NoFooter,
    /// A record past the reader's size limit, taken as corruption.
    #[error("{record} record of {len} bytes is over the {limit}-byte limit")]
    TooLarge {
        /// The record's name.
        record: &'static str,
        /// Its length, bytes.
        len: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// A chunk (or the summary section) that ends inside a record's opcode and length.
    #[error("a record's opcode and length run past the end of its chunk ({left} bytes left)")]
    PrefixPastChunkEnd {
        /// Bytes left in the chunk.
        left: u64,
    },
    /// A record inside a chunk (or the summary section) longer than what is left of it.
    #[error("{record} record of {len} bytes runs past the end of its chunk ({left} bytes left)")]
    PastChunkEnd {
        /// The record's name.
        record: &'static str,
        /// Its length, bytes.
        len: u64,
        /// Bytes left in the chunk.
        left: u64,
    },
    /// A field that runs past the end of its record.
    #[error("{record} record: field `{field}` runs past the end of the record")]
    FieldPastEnd {
        /// The record's name.
        record: &'static str,
        /// The field's name.
        field: &'static str,
    },
    /// A string field that is not UTF-8.
    #[error("{record} record: field `{field}` is not UTF-8")]
    NotUtf8 {
        /// The record's name.
        record: &'static str,
        /// The field's name.
        field: &'static str,
    },
    /// A chunk compressed with neither none (""), `zstd` nor `lz4`.
    #[error("chunk compression `{compression}` is not supported (none, zstd and lz4 are)")]
    UnknownCompression {
        /// The compression the chunk names.
        compression: String,
    },
    /// A chunk whose compressed bytes do not decompress.
    #[error("{compression} chunk does not decompress: {reason}")]
    Decompress {
        /// `zstd` or `lz4`.
        compression: &'static str,
        /// The decompressor's message.
        reason: String,
    },
    /// A chunk that decompresses to fewer bytes than its header says.
    #[error("chunk decompresses to {actual} bytes, its header says {expected}")]
    ChunkShort {
        /// Bytes its header gives.
        expected: u64,
        /// Bytes it decompressed to.
        actual: u64,
    },
    /// A chunk that decompresses to more bytes than its header says.
    #[error("chunk decompresses to more than the {expected} bytes its header says")]
    ChunkLong {
        /// Bytes its header gives.
        expected: u64,
    },
    /// A chunk whose CRC-32 differs from its header's.
    #[error("chunk CRC-32 is {actual:#010x}, its header says {expected:#010x}")]
    ChunkCrc {
        /// The CRC its header gives.
        expected: u32,
        /// The CRC of the decompressed bytes.
        actual: u32,
    },
    /// A chunk inside a chunk (the format has none).
    #[error("a chunk inside a chunk")]
    NestedChunk,
    /// A record inside a chunk (the reader's byte offset is the chunk's).
    #[error("at byte {offset} of the decompressed chunk: {source}")]
    InChunk {
        /// The record's offset in the decompressed chunk.
        offset: u64,
        /// What is wrong with it.
        source: Box<McapError>,
    },
    /// A message on a channel no Channel record declared before it.
    #[error("message {index} is on channel {channel}, which no Channel record declared")]
    UnknownChannel {
        /// The message's 0-based index in the file.
        index: u64,
        /// Its channel id.
        channel: u16,
    },
    /// The writer ran out of 16-bit ids.
    #[error("more than 65535 {what} in one file")]
    TooManyIds {
        /// `schemas` or `channels`.
        what: &'static str,
    },
    /// A field too long for its length prefix.
    #[error("{what} of {len} bytes does not fit a 32-bit length")]
    TooLong {
        /// The field.
        what: &'static str,
        /// Its length, bytes.
        len: usize,
    },
}

impl McapError {
    /// Whether the file was cut short (rather than corrupt): the reader reports these as
    /// [`ReadErrorKind::Truncated`](crate::io::ReadErrorKind::Truncated), like the other readers.
    pub fn is_truncation(&self) -> bool {
        matches!(
            self,
            McapError::PrefixCutShort { .. }
                | McapError::PastEnd { .. }
                | McapError::EndMagicCutShort { .. }
                | McapError::NoFooter
        )
    }

    /// This error, found in a chunk at `offset` of its decompressed bytes.
    pub fn in_chunk(self, offset: usize) -> McapError {
        McapError::InChunk { offset: offset as u64, source: Box::new(self) }
    }
}
