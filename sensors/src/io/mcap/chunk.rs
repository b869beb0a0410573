//! Chunk compression: none (""), zstd (ruzstd) and lz4 (the LZ4 frame format, lz4_flex), all
//! pure Rust. Decompressed chunks are checked against their header's size and CRC-32.

use super::error::McapError;
use super::records::{Chunk, RECORD_LIMIT};
use std::io::Read;

/// The compression the writer uses.
pub const WRITE_COMPRESSION: &str = "zstd";

/// The records of `chunk`, decompressed and checked.
pub fn decompress(chunk: &Chunk<'_>) -> Result<Vec<u8>, McapError> {
    let size = chunk.uncompressed_size;
    if size > RECORD_LIMIT {
        return Err(McapError::TooLarge { record: "decompressed Chunk", len: size, limit: RECORD_LIMIT });
    }
    let out = match chunk.compression {
        "" => chunk.records.to_vec(),
        "zstd" => zstd(chunk.records, size)?,
        "lz4" => lz4(chunk.records, size)?,
        other => return Err(McapError::UnknownCompression { compression: other.into() }),
    };
    check(&out, size, chunk.uncompressed_crc)?;
    Ok(out)
}

/// Decodes LZ4 frames (lz4_flex reads concatenated frames as one stream). Like [`zstd`], it
/// stops one byte past `size`: a chunk cannot make the reader allocate past its header's size.
fn lz4(src: &[u8], size: u64) -> Result<Vec<u8>, McapError> {
    let mut out = output_buffer(size);
    lz4_flex::frame::FrameDecoder::new(src)
        .take(size + 1)
        .read_to_end(&mut out)
        .map_err(|e| McapError::Decompress { compression: "lz4", reason: e.to_string() })?;
    Ok(out)
}

/// A buffer for `size` bytes of output. Reserved only up to 64 MiB: past that a corrupt
/// header's size costs memory only as far as the data really decompresses.
fn output_buffer(size: u64) -> Vec<u8> {
    Vec::with_capacity(size.min(64 << 20) as usize)
}

fn check(out: &[u8], size: u64, crc: u32) -> Result<(), McapError> {
    let actual = out.len() as u64;
    if actual > size {
        return Err(McapError::ChunkLong { expected: size });
    }
    if actual < size {
        return Err(McapError::ChunkShort { expected: size, actual });
    }
    // A zero CRC means the writer did not compute one.
    if crc != 0 {
        let actual = crc32fast::hash(out);
        if actual != crc {
            return Err(McapError::ChunkCrc { expected: crc, actual });
        }
    }
    Ok(())
}

/// Decodes zstd frames one after another (a zstd stream may hold several) until `src` ends
/// or there is more than `size` bytes of output.
fn zstd(mut src: &[u8], size: u64) -> Result<Vec<u8>, McapError> {
    let err = |e: &dyn std::fmt::Display| McapError::Decompress { compression: "zstd", reason: e.to_string() };
    let mut out = output_buffer(size);
    while !src.is_empty() && out.len() as u64 <= size {
        let before = src.len();
        let frame = ruzstd::decoding::StreamingDecoder::new(&mut src).map_err(|e| err(&e))?;
        frame.take(size + 1 - out.len() as u64).read_to_end(&mut out).map_err(|e| err(&e))?;
        if src.len() == before {
            return Err(err(&"a frame that takes no input"));
        }
    }
    Ok(out)
}

/// `records` compressed with [`WRITE_COMPRESSION`].
pub fn compress(records: &[u8]) -> Vec<u8> {
    ruzstd::encoding::compress_to_vec(records, ruzstd::encoding::CompressionLevel::Fastest)
}
