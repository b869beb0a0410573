//! Why a record of a ROS 1 bag cannot be read: its header fields, its length, its chunk.
//! The reader adds the file and the record's byte offset ([`ReadError`](crate::io::ReadError)).

/// What is wrong with one record (or the chunk it is in).
#[derive(Debug, thiserror::Error)]
pub enum BagRecordError {
    /// A header ends inside a field's length.
    #[error("header field length cut short")]
    FieldLengthCutShort,
    /// A header field longer than the rest of the header.
    #[error("header field of {len} bytes exceeds the {left} left")]
    FieldTooLong {
        /// The field's length, bytes.
        len: usize,
        /// Bytes left in the header.
        left: usize,
    },
    /// A header field that is not `name=value`.
    #[error("header field without `=`")]
    FieldWithoutEquals,
    /// A field the record needs is not in its header.
    #[error("record header has no `{name}` field")]
    MissingField {
        /// The field's name.
        name: String,
    },
    /// A fixed-size field (op, conn, time, ...) of the wrong size.
    #[error("field `{name}` has {len} bytes, expected {expected}")]
    FieldSize {
        /// The field's name.
        name: String,
        /// Its size, bytes.
        len: usize,
        /// The size it must have.
        expected: usize,
    },
    /// A text field that is not UTF-8.
    #[error("field `{name}` is not UTF-8")]
    FieldNotUtf8 {
        /// The field's name.
        name: String,
    },
    /// A record in a chunk ends inside its header or data length.
    #[error("record length cut short")]
    LengthCutShort,
    /// A record in a chunk whose header runs past the chunk's end.
    #[error("record header of {len} bytes cut short")]
    HeaderCutShort {
        /// The header's length, bytes.
        len: usize,
    },
    /// A record in a chunk whose data runs past the chunk's end.
    #[error("record data of {len} bytes cut short")]
    DataCutShort {
        /// The data's length, bytes.
        len: usize,
    },
    /// The first record after the magic line is not the bag header.
    #[error("first record is not the bag header")]
    NotBagHeader,
    /// A message on a connection no connection record declared.
    #[error("message on unknown connection {conn}")]
    UnknownConnection {
        /// The message's connection id.
        conn: u32,
    },
    /// A chunk whose uncompressed size is past the reader's limit.
    #[error("chunk of {size} bytes is implausibly large")]
    ChunkTooLarge {
        /// The size its header gives, bytes.
        size: u32,
    },
    /// A chunk compressed with neither `none`, `lz4` nor `bz2`.
    #[error("chunk compression `{compression}` is not supported")]
    UnsupportedCompression {
        /// The compression its header names.
        compression: String,
    },
    /// A chunk that does not decompress.
    #[error("{compression} chunk: {source}")]
    Decompress {
        /// `lz4` or `bz2`.
        compression: &'static str,
        /// The decompressor's error.
        source: std::io::Error,
    },
    /// A chunk that decompresses to another size than its header says.
    #[error("chunk decompresses to {} bytes, its header says {expected}", decompressed(*.actual, *.expected))]
    ChunkSize {
        /// Bytes it decompressed to (one more than `expected` when there is more: the reader
        /// stops there).
        actual: usize,
        /// Bytes its header gives.
        expected: u32,
    },
    /// A record inside a chunk (the reader's byte offset is the chunk's).
    #[error("in chunk: {0}")]
    InChunk(Box<BagRecordError>),
}

/// "N", or "more than N" when the reader stopped past the expected size.
fn decompressed(actual: usize, expected: u32) -> String {
    if actual > expected as usize {
        format!("more than {expected}")
    } else {
        actual.to_string()
    }
}
