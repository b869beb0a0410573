//! The records of one MCAP file in file order, chunks opened in place: one top-level record or
//! one decompressed chunk in memory at a time, so files of any size work. Records the reader
//! has no use for (indexes, attachments, metadata, private records) are skipped by seeking
//! over them, never read. The stream ends at Data End (the summary after it only repeats
//! what came before) or at the Footer.

use super::chunk::decompress;
use super::error::McapError;
use super::records::{self, *};
use crate::io::error::{Location, ReadError, ReadErrorKind};
use std::fs::File;
use std::io::{BufReader, Read};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// Where the next record is.
enum Next {
    /// In the decompressed chunk.
    Chunk(u8, Range<usize>),
    /// The top-level record just read.
    Top(u8),
    End,
}

pub struct Linear {
    pub path: PathBuf,
    file: BufReader<File>,
    len: u64,
    /// Offset of the next top-level record.
    pos: u64,
    /// Offset of the current top-level record (a chunk's, while its records are read).
    at: u64,
    /// The body of the current top-level record.
    body: Vec<u8>,
    chunk: Vec<u8>,
    chunk_pos: usize,
    ended: bool,
    current: Next,
}

impl Linear {
    /// Opens `path` and checks the magic and the Header.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        let f = File::open(path).map_err(|e| ReadError::io(path, e))?;
        let len = f.metadata().map_err(|e| ReadError::io(path, e))?.len();
        let mut l = Linear {
            path: path.to_path_buf(),
            file: BufReader::with_capacity(1 << 20, f),
            len,
            pos: 0,
            at: 0,
            body: Vec::new(),
            chunk: Vec::new(),
            chunk_pos: 0,
            ended: false,
            current: Next::End,
        };
        let mut magic = [0u8; 8];
        if l.file.read_exact(&mut magic).is_err() || &magic != MAGIC {
            return Err(l.fail(McapError::BadMagic));
        }
        l.pos = 8;
        l.at = 8;
        let (opcode, n) = l.prefix()?;
        if opcode != OP_HEADER {
            return Err(l.fail(McapError::NoHeader { opcode }));
        }
        l.skip(n)?;
        Ok(l)
    }

    /// An error at the current record.
    pub fn fail(&self, e: McapError) -> ReadError {
        ReadError::new(&self.path, Location::Byte(self.at), e.into())
    }

    fn io(&self, e: std::io::Error) -> ReadError {
        ReadError::new(&self.path, Location::Byte(self.at), ReadErrorKind::Io(e))
    }

    /// Moves to the next record; false at the end of the data section.
    pub fn advance(&mut self) -> Result<bool, ReadError> {
        self.current = self.find_next()?;
        Ok(!matches!(self.current, Next::End))
    }

    /// The record [`Linear::advance`] moved to (call it only after `advance` returned true).
    pub fn record(&self) -> Result<Record<'_>, ReadError> {
        match &self.current {
            Next::End => Err(self.fail(McapError::NoFooter)),
            Next::Top(opcode) => records::parse(*opcode, &self.body).map_err(|e| self.fail(e)),
            Next::Chunk(opcode, body) => records::parse(*opcode, &self.chunk[body.clone()])
                .map_err(|e| self.fail(e.in_chunk(body.start - PREFIX_LEN))),
        }
    }

    /// Finds the next record the reader uses, opening chunks and skipping the rest.
    fn find_next(&mut self) -> Result<Next, ReadError> {
        loop {
            if self.chunk_pos < self.chunk.len() {
                return self.in_chunk();
            }
            if self.ended {
                return Ok(Next::End);
            }
            self.at = self.pos;
            let (opcode, n) = self.prefix()?;
            match opcode {
                OP_SCHEMA | OP_CHANNEL | OP_MESSAGE => {
                    self.read_body(opcode, n)?;
                    return Ok(Next::Top(opcode));
                }
                OP_CHUNK => self.open_chunk(n)?,
                OP_DATA_END => {
                    self.skip(n)?;
                    self.ended = true;
                }
                OP_FOOTER => {
                    self.read_body(opcode, n)?;
                    self.end_magic()?;
                    self.ended = true;
                }
                _ => self.skip(n)?,
            }
        }
    }

    /// The next record of the open chunk.
    fn in_chunk(&mut self) -> Result<Next, ReadError> {
        let offset = self.chunk_pos;
        let (opcode, body, n) = records::split(&self.chunk[offset..]).map_err(|e| self.fail(e.in_chunk(offset)))?;
        if opcode == OP_CHUNK {
            return Err(self.fail(McapError::NestedChunk.in_chunk(offset)));
        }
        let start = offset + PREFIX_LEN;
        let body = start..start + body.len();
        self.chunk_pos += n;
        Ok(Next::Chunk(opcode, body))
    }

    /// Reads and decompresses the chunk whose body is `n` bytes.
    fn open_chunk(&mut self, n: u64) -> Result<(), ReadError> {
        self.read_body(OP_CHUNK, n)?;
        let chunk = records::chunk(&self.body).and_then(|c| decompress(&c));
        self.chunk = chunk.map_err(|e| self.fail(e))?;
        self.chunk_pos = 0;
        // The compressed bytes are no longer needed; a large chunk should not stay in memory twice.
        if self.body.capacity() > 4 << 20 {
            self.body = Vec::new();
        }
        Ok(())
    }

    /// Reads a record's opcode and length; checks the length against the file.
    fn prefix(&mut self) -> Result<(u8, u64), ReadError> {
        let left = self.len.saturating_sub(self.pos);
        if left == 0 {
            return Err(self.fail(McapError::NoFooter));
        }
        if left < PREFIX_LEN as u64 {
            return Err(self.fail(McapError::PrefixCutShort { left }));
        }
        let mut p = [0u8; PREFIX_LEN];
        self.file.read_exact(&mut p).map_err(|e| self.io(e))?;
        self.pos += PREFIX_LEN as u64;
        let opcode = p[0];
        let n = u64::from_le_bytes(p[1..].try_into().expect("8 bytes"));
        let left = left - PREFIX_LEN as u64;
        if n > left {
            return Err(self.fail(McapError::PastEnd { record: records::name(opcode), len: n, left }));
        }
        Ok((opcode, n))
    }

    /// Reads a body of `n` bytes (already checked against the file's length) into `self.body`.
    fn read_body(&mut self, opcode: u8, n: u64) -> Result<(), ReadError> {
        if n > RECORD_LIMIT {
            return Err(self.fail(McapError::TooLarge { record: records::name(opcode), len: n, limit: RECORD_LIMIT }));
        }
        self.body.clear();
        self.body.resize(n as usize, 0);
        self.file.read_exact(&mut self.body).map_err(|e| self.io(e))?;
        self.pos += n;
        Ok(())
    }

    fn skip(&mut self, n: u64) -> Result<(), ReadError> {
        // `n` was checked against the file's length, so it fits an i64.
        self.file.seek_relative(n as i64).map_err(|e| self.io(e))?;
        self.pos += n;
        Ok(())
    }

    /// The magic after the Footer.
    fn end_magic(&mut self) -> Result<(), ReadError> {
        let left = self.len - self.pos;
        if left < MAGIC.len() as u64 {
            return Err(self.fail(McapError::EndMagicCutShort { left }));
        }
        let mut magic = [0u8; 8];
        self.file.read_exact(&mut magic).map_err(|e| self.io(e))?;
        self.pos += 8;
        if &magic != MAGIC {
            return Err(self.fail(McapError::BadEndMagic));
        }
        Ok(())
    }
}
