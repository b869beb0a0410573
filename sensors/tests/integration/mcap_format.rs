//! MCAP files built by hand, record by record, in the layouts other writers use: no chunks and
//! no summary; chunks uncompressed, lz4 and zstd (tiny encoders below, independent of the
//! crate's); and broken files, which give errors naming the byte offset. And the layout of our
//! writer's files, checked against the spec: indexes, offsets and CRCs.

use crate::common::*;
use sensors::io::mcap::McapError;
use sensors::io::ros::convert::RosEncoder;
use sensors::io::ros::wire::Dialect;
use sensors::io::*;
use std::collections::HashMap;
use std::path::Path;

const MAGIC: &[u8] = b"\x89MCAP0\r\n";
const CDR: Dialect = Dialect::Cdr { big_endian: false };

fn rec(opcode: u8, body: &[u8]) -> Vec<u8> {
    let mut r = vec![opcode];
    r.extend_from_slice(&(body.len() as u64).to_le_bytes());
    r.extend_from_slice(body);
    r
}

/// A u32-length-prefixed string (or bytes).
fn s(x: impl AsRef<[u8]>) -> Vec<u8> {
    let x = x.as_ref();
    [&(x.len() as u32).to_le_bytes()[..], x].concat()
}

fn header() -> Vec<u8> {
    rec(0x01, &[s("ros2"), s("hand-made")].concat())
}

fn data_end() -> Vec<u8> {
    rec(0x0F, &0u32.to_le_bytes())
}

/// A Footer without summary, and the closing magic.
fn footer() -> Vec<u8> {
    [rec(0x02, &[0u8; 20]), MAGIC.to_vec()].concat()
}

/// The records of `sample_records()` as Schema, Channel and Message records, each declared
/// before its first use.
fn content() -> Vec<Vec<u8>> {
    let mut enc = RosEncoder::new(&RosWriteOptions::default(), CDR);
    let (mut schemas, mut channels) = (HashMap::<&str, u16>::new(), HashMap::<String, u16>::new());
    let mut out = Vec::new();
    for r in sample_records() {
        for m in enc.encode(&r) {
            let n = schemas.len() as u16 + 1;
            let schema = *schemas.entry(m.kind.ros2_name()).or_insert_with(|| {
                let def = m.kind.definition(CDR);
                out.push(rec(0x03, &[&n.to_le_bytes()[..], &s(m.kind.ros2_name()), &s("ros2msg"), &s(def)].concat()));
                n
            });
            let n = channels.len() as u16 + 1;
            let channel = *channels.entry(m.topic.clone()).or_insert_with(|| {
                let body = [&n.to_le_bytes()[..], &schema.to_le_bytes(), &s(&m.topic), &s("cdr"), &0u32.to_le_bytes()];
                out.push(rec(0x04, &body.concat()));
                n
            });
            let t = (m.time.0 as u64).to_le_bytes();
            out.push(rec(0x05, &[&channel.to_le_bytes()[..], &0u32.to_le_bytes(), &t, &t, &m.data].concat()));
        }
    }
    out
}

fn crc32(b: &[u8]) -> u32 {
    // Bitwise CRC-32 (IEEE, reflected), as MCAP uses.
    let mut c = !0u32;
    for &x in b {
        c ^= x as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { (c >> 1) ^ 0xEDB8_8320 } else { c >> 1 };
        }
    }
    !c
}

/// A Chunk record of `records`, compressed by `compress` and named `compression`.
fn chunk(records: &[u8], compression: &str, compress: fn(&[u8]) -> Vec<u8>) -> Vec<u8> {
    let data = compress(records);
    let mut b = Vec::new();
    b.extend_from_slice(&[0u8; 16]); // message start and end time: not used by readers
    b.extend_from_slice(&(records.len() as u64).to_le_bytes());
    b.extend_from_slice(&crc32(records).to_le_bytes());
    b.extend_from_slice(&s(compression));
    b.extend_from_slice(&(data.len() as u64).to_le_bytes());
    b.extend_from_slice(&data);
    rec(0x06, &b)
}

/// An LZ4 frame (no content size, no checksums, independent 64 KiB blocks) whose blocks are
/// alternately stored and literal-only compressed blocks.
fn lz4(data: &[u8]) -> Vec<u8> {
    // Magic; FLG 0x60 (version 1, independent blocks); BD 0x40 (64 KiB); header checksum 0x82
    // (the second byte of xxh32 of FLG and BD).
    let mut f = vec![0x04, 0x22, 0x4D, 0x18, 0x60, 0x40, 0x82];
    for (i, block) in data.chunks(60_000).enumerate() {
        if i % 2 == 0 {
            f.extend_from_slice(&(block.len() as u32 | 0x8000_0000).to_le_bytes());
            f.extend_from_slice(block);
            continue;
        }
        // One sequence of literals only: token, length in 255s past 15, the bytes.
        let mut b = vec![0xF0];
        let mut n = block.len() - 15;
        while n >= 255 {
            b.push(255);
            n -= 255;
        }
        b.push(n as u8);
        b.extend_from_slice(block);
        f.extend_from_slice(&(b.len() as u32).to_le_bytes());
        f.extend_from_slice(&b);
    }
    f.extend_from_slice(&0u32.to_le_bytes());
    f
}

/// Two zstd frames (the halves of `data`): the output of concatenated frames is the
/// concatenation of their outputs.
fn zstd(data: &[u8]) -> Vec<u8> {
    let (a, b) = data.split_at(data.len() / 2);
    [zstd_frame(a), zstd_frame(b)].concat()
}

/// Runs of 16 or more equal bytes are RLE blocks; the rest are raw blocks.
fn zstd_frame(data: &[u8]) -> Vec<u8> {
    // Magic; descriptor 0xE0: single segment, 8-byte content size, no checksum, no dictionary.
    let mut f = vec![0x28, 0xB5, 0x2F, 0xFD, 0xE0];
    f.extend_from_slice(&(data.len() as u64).to_le_bytes());
    // (type, size, bytes): type 0 raw, 1 RLE (one byte, repeated `size` times).
    let mut blocks: Vec<(u32, usize, &[u8])> = Vec::new();
    let mut i = 0;
    while i < data.len() {
        let run = data[i..].iter().take(100_000).take_while(|&&x| x == data[i]).count();
        if run >= 16 {
            blocks.push((1, run, &data[i..i + 1]));
            i += run;
            continue;
        }
        match blocks.last_mut() {
            Some((0, n, b)) if *n < 100_000 => {
                *n += 1;
                *b = &data[i + 1 - *n..i + 1];
            }
            _ => blocks.push((0, 1, &data[i..i + 1])),
        }
        i += 1;
    }
    if blocks.is_empty() {
        blocks.push((0, 0, &[]));
    }
    let last = blocks.len() - 1;
    for (k, (ty, size, bytes)) in blocks.into_iter().enumerate() {
        // Block header: 3 bytes, the last-block bit, the type and the size.
        let h = (k == last) as u32 | ty << 1 | (size as u32) << 3;
        f.extend_from_slice(&h.to_le_bytes()[..3]);
        f.extend_from_slice(bytes);
    }
    f
}

/// Magic, Header, the content in three chunks of `compression`, Data End, Footer.
fn chunked(compression: &str, compress: fn(&[u8]) -> Vec<u8>) -> Vec<u8> {
    let c = content();
    let mut f = [MAGIC, &header()].concat();
    for part in c.chunks(c.len() / 3 + 1) {
        f.extend_from_slice(&chunk(&part.concat(), compression, compress));
    }
    [f, data_end(), footer()].concat()
}

fn read(path: &Path) -> Vec<sensors::Record> {
    collect(McapReader::open(path, &RosReadOptions::default()).unwrap())
}

#[test]
fn unchunked_file_without_summary() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("plain.mcap");
    std::fs::write(&p, [MAGIC, &header(), &content().concat(), &data_end(), &footer()].concat()).unwrap();
    assert_same(&read(&p), &sample_records());
}

#[test]
fn uncompressed_and_lz4_chunks() {
    let d = tempfile::tempdir().unwrap();
    for (name, compress) in [("", (|b: &[u8]| b.to_vec()) as fn(&[u8]) -> Vec<u8>), ("lz4", lz4)] {
        let p = d.path().join(format!("c{name}.mcap"));
        std::fs::write(&p, chunked(name, compress)).unwrap();
        assert_same(&read(&p), &sample_records());
    }
}

#[test]
fn zstd_chunks_of_two_frames() {
    // The content has runs for RLE blocks (zero covariances), so both block types are read.
    assert!(content().concat().windows(16).any(|w| w.iter().all(|&x| x == w[0])));
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("z.mcap");
    std::fs::write(&p, chunked("zstd", zstd)).unwrap();
    assert_same(&read(&p), &sample_records());
}

/// The error of opening and reading `bytes` as an MCAP file.
fn error_of(bytes: &[u8]) -> ReadError {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("bad.mcap");
    std::fs::write(&p, bytes).unwrap();
    match McapReader::open(&p, &RosReadOptions::default()) {
        Err(e) => e,
        Ok(r) => first_error(r),
    }
}

fn mcap_kind(e: &ReadError) -> &McapError {
    match &*e.kind {
        ReadErrorKind::Mcap(m) => m,
        k => panic!("expected an MCAP error, got {k}"),
    }
}

/// A file of three uncompressed chunks with one of them changed by `edit(chunk_body)`.
fn with_bad_chunk(edit: impl Fn(&mut Vec<u8>)) -> (Vec<u8>, u64) {
    let c = content();
    let mut f = [MAGIC, &header()].concat();
    let mut at = 0;
    for (i, part) in c.chunks(c.len() / 3 + 1).enumerate() {
        let mut ch = chunk(&part.concat(), "", |b| b.to_vec());
        if i == 1 {
            at = f.len() as u64;
            let mut body = ch[9..].to_vec();
            edit(&mut body);
            ch = rec(0x06, &body);
        }
        f.extend_from_slice(&ch);
    }
    ([f, data_end(), footer()].concat(), at)
}

#[test]
fn broken_files_say_what_and_where() {
    let e = error_of(b"not an MCAP file at all");
    assert!(matches!(mcap_kind(&e), McapError::BadMagic) && e.location == Location::Byte(0), "{e}");
    assert!(e.to_string().contains("byte 0: corrupt file: not an MCAP file (bad magic)"), "{e}");

    // A chunk's records that do not match its CRC, its size, or name an unknown compression.
    let (f, at) = with_bad_chunk(|b| {
        let last = b.len() - 1;
        b[last] ^= 1;
    });
    let e = error_of(&f);
    assert!(matches!(mcap_kind(&e), McapError::ChunkCrc { .. }) && e.location == Location::Byte(at), "{e}");
    let (f, at) = with_bad_chunk(|b| b[16] = b[16].wrapping_add(1));
    let e = error_of(&f);
    assert!(matches!(mcap_kind(&e), McapError::ChunkShort { .. }) && e.location == Location::Byte(at), "{e}");
    let (f, _) = with_bad_chunk(|b| b[16] = b[16].wrapping_sub(1));
    assert!(matches!(mcap_kind(&error_of(&f)), McapError::ChunkLong { .. }));
    let (f, at) = with_bad_chunk(|b| {
        // Compression "" -> "br": two more bytes in the string, the records length after it.
        let rest = b.split_off(32);
        b.truncate(28);
        b.extend_from_slice(&s("br"));
        b.extend_from_slice(&rest);
    });
    let e = error_of(&f);
    let McapError::UnknownCompression { compression } = mcap_kind(&e) else { panic!("{e}") };
    assert!(compression == "br" && e.location == Location::Byte(at), "{e}");

    // A chunk inside a chunk, and a record running past its chunk's end, with their offset in it.
    let inner = chunk(b"", "", |b| b.to_vec());
    let f = [MAGIC, &header(), &chunk(&inner, "", |b| b.to_vec()), &data_end(), &footer()].concat();
    let e = error_of(&f);
    assert!(matches!(mcap_kind(&e), McapError::InChunk { offset: 0, .. }), "{e}");
    assert!(e.to_string().contains("at byte 0 of the decompressed chunk: a chunk inside a chunk"), "{e}");
    let mut cut = rec(0x05, &[0u8; 30]);
    cut.truncate(20);
    let f = [MAGIC, &header(), &chunk(&cut, "", |b| b.to_vec()), &data_end(), &footer()].concat();
    let e = error_of(&f);
    assert!(e.to_string().contains("Message record of 30 bytes runs past the end of its chunk (11 bytes left)"), "{e}");

    // A message before its channel.
    let c = content();
    let msg = c.iter().position(|r| r[0] == 0x05).unwrap();
    let f = [MAGIC, &header(), &c[msg], &c.concat(), &data_end(), &footer()].concat();
    let e = error_of(&f);
    assert!(matches!(mcap_kind(&e), McapError::UnknownChannel { index: 0, .. }), "{e}");
    assert_eq!(e.location, Location::Byte((MAGIC.len() + header().len()) as u64));
}

#[test]
fn cut_files_are_truncated_with_the_offset() {
    let c = content();
    let body = [MAGIC, &header(), &c.concat()].concat();
    // Cut inside the 11th record: its offset is where it starts.
    let at: usize = MAGIC.len() + header().len() + c[..10].iter().map(Vec::len).sum::<usize>();
    let e = error_of(&body[..at + 20]);
    assert!(matches!(*e.kind, ReadErrorKind::Truncated(_)) && e.location == Location::Byte(at as u64), "{e}");
    assert!(e.to_string().contains("runs past the end of the file"), "{e}");
    // Cut between records (a recorder that was killed): the records, then the truncation.
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("cut.mcap");
    std::fs::write(&p, &body).unwrap();
    let r: Vec<_> = McapReader::open(&p, &RosReadOptions::default()).unwrap().collect();
    let (ok, err): (Vec<_>, Vec<_>) = r.into_iter().partition(|r| r.is_ok());
    // The stream ends at the error: records still in the 0.1 s reorder window are not released.
    let ok: Vec<_> = ok.into_iter().map(Result::unwrap).collect();
    let all = sample_records();
    assert_same(&ok, &all[..ok.len()]);
    assert!(ok.last().unwrap().time().0 >= all.last().unwrap().time().0 - 110_000_000);
    let e = err.into_iter().next().unwrap().unwrap_err();
    assert!(e.to_string().contains("file is truncated: the file ends without a Footer"), "{e}");
    assert_eq!(e.location, Location::Byte(body.len() as u64));
}

#[test]
fn huge_record_lengths_are_refused_before_allocating() {
    // A sparse 3 GiB file whose first record claims 2 GiB: in the file, over the 1 GiB limit.
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("huge.mcap");
    let mut f = [MAGIC, &header()].concat();
    let at = f.len() as u64;
    f.push(0x05);
    f.extend_from_slice(&(2u64 << 30).to_le_bytes());
    std::fs::write(&p, &f).unwrap();
    std::fs::OpenOptions::new().write(true).open(&p).unwrap().set_len(3 << 30).unwrap();
    let e = McapReader::open(&p, &RosReadOptions::default()).err().unwrap();
    assert!(matches!(mcap_kind(&e), McapError::TooLarge { .. }) && e.location == Location::Byte(at), "{e}");
    // A chunk that claims to decompress to 2 GiB.
    let (f, at) = with_bad_chunk(|b| b[16..24].copy_from_slice(&(2u64 << 30).to_le_bytes()));
    let e = error_of(&f);
    assert!(matches!(mcap_kind(&e), McapError::TooLarge { .. }) && e.location == Location::Byte(at), "{e}");
}

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes(b[at..at + 2].try_into().unwrap())
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn u64_at(b: &[u8], at: usize) -> u64 {
    u64::from_le_bytes(b[at..at + 8].try_into().unwrap())
}

/// Opcode and body of the record at `at`.
fn record_at(f: &[u8], at: usize) -> (u8, &[u8]) {
    let n = u64_at(f, at + 1) as usize;
    (f[at], &f[at + 9..at + 9 + n])
}

/// `r`, `k` seconds later.
fn shifted(r: sensors::Record, k: i64) -> sensors::Record {
    use sensors::Record::*;
    let dt = |t: sensors::Time| sensors::Time(t.0 + k * 1_000_000_000);
    match r {
        Imu(mut s) => {
            s.t = dt(s.t);
            Imu(s)
        }
        Radar(mut s) => {
            s.t = dt(s.t);
            Radar(s)
        }
        GroundTruth(mut s) => {
            s.t = dt(s.t);
            GroundTruth(s)
        }
        Baro(mut s) => {
            s.t = dt(s.t);
            Baro(s)
        }
    }
}

/// Our writer's file, walked by the spec: Data End's CRC, the summary groups and their
/// Summary Offsets, each Chunk Index pointing at its chunk and Message Index records, the
/// Statistics, and the Footer's CRC.
#[test]
fn writer_layout_follows_the_spec() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("w.mcap");
    let mut w = McapWriter::create(&p, &RosWriteOptions::default()).unwrap();
    // Enough messages for several chunks: the sample recording 40 times, a second apart.
    let recs: Vec<_> = (0..40).flat_map(|k| sample_records().into_iter().map(move |r| shifted(r, k))).collect();
    recs.iter().for_each(|r| w.write(r).unwrap());
    w.finish().unwrap();
    let f = std::fs::read(&p).unwrap();
    assert!(f.starts_with(MAGIC) && f.ends_with(MAGIC));
    let footer_at = f.len() - 8 - 29;
    let (op, footer) = record_at(&f, footer_at);
    assert_eq!((op, footer.len()), (0x02, 20));
    let (summary_start, offsets_start) = (u64_at(footer, 0) as usize, u64_at(footer, 8) as usize);
    assert_eq!(u32_at(footer, 16), crc32(&f[summary_start..footer_at + 25]), "summary CRC");
    // Data End: the last record before the summary, with the CRC of everything before it.
    let data_end_at = summary_start - 13;
    let (op, body) = record_at(&f, data_end_at);
    assert_eq!((op, u32_at(body, 0)), (0x0F, crc32(&f[..data_end_at])));
    // Summary Offsets: each group is the run of records of its opcode.
    let mut groups = HashMap::new();
    let mut at = offsets_start;
    while at < footer_at {
        let (op, body) = record_at(&f, at);
        assert_eq!(op, 0x0E);
        groups.insert(body[0], (u64_at(body, 1) as usize, u64_at(body, 9) as usize));
        at += 9 + body.len();
    }
    let mut seen = Vec::new();
    for (&opcode, &(start, len)) in &groups {
        let mut at = start;
        while at < start + len {
            let (op, body) = record_at(&f, at);
            assert_eq!(op, opcode);
            seen.push((op, at, body.to_vec()));
            at += 9 + body.len();
        }
        assert_eq!(at, start + len);
    }
    let total: usize = groups.values().map(|g| g.1).sum();
    assert_eq!(summary_start + total, offsets_start, "the groups fill the summary");
    assert_eq!(groups.keys().copied().collect::<std::collections::BTreeSet<_>>(), [0x03, 0x04, 0x08, 0x0B].into());
    let chunk_indexes: Vec<_> = seen.iter().filter(|r| r.0 == 0x08).collect();
    assert!(chunk_indexes.len() >= 3, "{} chunks", chunk_indexes.len());
    let mut messages = 0;
    for (_, _, ci) in chunk_indexes {
        let (chunk_at, chunk_len) = (u64_at(ci, 16) as usize, u64_at(ci, 24) as usize);
        let (op, chunk) = record_at(&f, chunk_at);
        assert_eq!((op, 9 + chunk.len()), (0x06, chunk_len));
        assert_eq!(&chunk[..16], &ci[..16], "start and end times");
        let map_len = u32_at(ci, 32) as usize;
        let map = &ci[36..36 + map_len];
        let index_len = u64_at(ci, 36 + map_len) as usize;
        assert_eq!(&ci[44 + map_len..48 + map_len], &4u32.to_le_bytes());
        assert_eq!(&ci[48 + map_len..52 + map_len], b"zstd");
        assert_eq!(u64_at(ci, 60 + map_len), u64_at(chunk, 16), "uncompressed size");
        // The Message Index records follow the chunk, one per channel, as the map says.
        let mut at = chunk_at + chunk_len;
        for entry in map.chunks(10) {
            assert_eq!(u64_at(entry, 2) as usize, at);
            let (op, mi) = record_at(&f, at);
            assert_eq!((op, u16_at(mi, 0)), (0x07, u16_at(entry, 0)));
            messages += u32_at(mi, 2) as usize / 16;
            at += 9 + mi.len();
        }
        assert_eq!(at, chunk_at + chunk_len + index_len);
    }
    let stats = &seen.iter().find(|r| r.0 == 0x0B).unwrap().2;
    assert_eq!(u64_at(stats, 0) as usize, recs.len());
    assert_eq!(messages, recs.len());
    assert_eq!(u64_at(stats, 26), T0 as u64);
    assert_same(&read(&p), &recs);
}
