//! The TI mmWave UART data-port parser (sensors::io::ti_uart) against frames made by an encoder
//! written here from the SDK 3.x format description (docs/ti-uart.md), not from the parser:
//! round trips at any chunking, arbitrary and corrupted bytes, cut streams, frame-number
//! warnings, the axes and Doppler conventions, receive-time stamps and the capture reader.

use eskf::Time;
use nalgebra::Vector3;
use proptest::prelude::*;
use sensors::io::ti_uart::*;

// ---------------------------------------------------------------------------------------------
// The encoder: 40-byte header (magic word, then version, totalPacketLen, platform, frameNumber,
// timeCpuCycles, numDetectedObj, numTLVs, subFrameNumber as u32 LE), TLVs (type u32, payload
// length u32, payload), padding to a multiple of 32 bytes that totalPacketLen includes.

const MAGIC_WORD: [u8; 8] = [0x02, 0x01, 0x04, 0x03, 0x06, 0x05, 0x08, 0x07];
const SDK_3_5: u32 = 0x0305_0004;
const AWR1843: u32 = 0x000A_1843;

#[derive(Clone, Debug, PartialEq)]
struct Pt {
    x: f32,
    y: f32,
    z: f32,
    v: f32,
    snr: i16,
    noise: i16,
}

#[derive(Clone, Debug)]
struct Spec {
    number: u32,
    sub_frame: u32,
    version: u32,
    points: Vec<Pt>,
    side_info: bool,
    /// Other TLVs (range profile, stats, ...), sent between the points and the side info.
    extras: Vec<(u32, Vec<u8>)>,
    pad: u8,
}

impl Spec {
    fn new(number: u32, points: Vec<Pt>) -> Self {
        Spec { number, sub_frame: 0, version: SDK_3_5, points, side_info: true, extras: vec![], pad: 0 }
    }
}

fn le(v: u32) -> [u8; 4] {
    v.to_le_bytes()
}

fn tlvs_of(s: &Spec) -> Vec<(u32, Vec<u8>)> {
    let mut t = Vec::new();
    if !s.points.is_empty() {
        let b = s.points.iter().flat_map(|p| [p.x, p.y, p.z, p.v].into_iter().flat_map(f32::to_le_bytes)).collect();
        t.push((1, b));
    }
    t.extend(s.extras.iter().cloned());
    if s.side_info && !s.points.is_empty() {
        let b = s.points.iter().flat_map(|p| [p.snr.to_le_bytes(), p.noise.to_le_bytes()].concat()).collect();
        t.push((7, b));
    }
    t
}

fn encode(s: &Spec) -> Vec<u8> {
    let tlvs = tlvs_of(s);
    let used = 40 + tlvs.iter().map(|(_, p)| 8 + p.len()).sum::<usize>();
    let total = used.div_ceil(32) * 32;
    let mut out = MAGIC_WORD.to_vec();
    let fields = [s.version, total as u32, AWR1843, s.number, 0x1234_5678, s.points.len() as u32, tlvs.len() as u32];
    fields.iter().chain([s.sub_frame].iter()).for_each(|&f| out.extend(le(f)));
    for (ty, p) in &tlvs {
        out.extend(le(*ty));
        out.extend(le(p.len() as u32));
        out.extend(p);
    }
    out.resize(total, s.pad);
    out
}

/// Offsets of the TLV headers in an encoded frame.
fn tlv_header_offsets(s: &Spec) -> Vec<usize> {
    let mut at = 40;
    tlvs_of(s)
        .iter()
        .map(|(_, p)| {
            let here = at;
            at += 8 + p.len();
            here
        })
        .collect()
}

fn pt(x: f32, y: f32, z: f32, v: f32) -> Pt {
    Pt { x, y, z, v, snr: (10.0 * (x + y).abs()) as i16, noise: -300 }
}

fn some_points(n: usize, seed: u32) -> Vec<Pt> {
    (0..n).map(|i| pt(i as f32 * 0.5 - 2.0, 3.0 + seed as f32 * 0.1, 0.25 * i as f32, -1.0 + 0.01 * i as f32)).collect()
}

// ---------------------------------------------------------------------------------------------
// Running the parser.

#[derive(Default, Debug)]
struct Out {
    frames: Vec<ReceivedFrame>,
    warnings: Vec<StreamWarning>,
}

/// Pushes `bytes` in chunks of the given sizes (cycled), drains after each, then finishes.
fn run_chunked(bytes: &[u8], chunks: &[usize]) -> Out {
    let mut s = TiUartStream::default();
    let mut out = Out::default();
    let mut drain = |s: &mut TiUartStream| {
        while let Some(e) = s.next_event() {
            match e {
                Event::Frame(f) => out.frames.push(f),
                Event::Warning(w) => out.warnings.push(w),
            }
        }
    };
    let mut pos = 0;
    for &c in chunks.iter().cycle() {
        if pos >= bytes.len() {
            break;
        }
        let end = (pos + c.max(1)).min(bytes.len());
        s.push(&bytes[pos..end]);
        drain(&mut s);
        pos = end;
    }
    s.finish();
    drain(&mut s);
    out
}

fn run(bytes: &[u8]) -> Out {
    run_chunked(bytes, &[bytes.len().max(1)])
}

/// The points of a parsed frame in the encoder's terms.
fn pts_of(f: &Frame) -> Vec<Pt> {
    let side = f.side_info.clone();
    f.points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let s = side.as_ref().map_or(SideInfo { snr: 0, noise: 0 }, |s| s[i]);
            Pt { x: p.x, y: p.y, z: p.z, v: p.velocity, snr: s.snr, noise: s.noise }
        })
        .collect()
}

fn numbers(o: &Out) -> Vec<u32> {
    o.frames.iter().map(|f| f.frame.header.frame_number).collect()
}

fn skipped_total(o: &Out) -> u64 {
    o.warnings.iter().map(|w| if let StreamWarning::Skipped { len, .. } = w { *len } else { 0 }).sum()
}

/// Frames and skipped runs tile the stream: no byte is unaccounted for, and only a frame's
/// last 7 bytes may also begin the next frame.
fn assert_tiles(o: &Out, total: usize) {
    let mut iv: Vec<(u64, u64)> =
        o.frames.iter().map(|f| (f.at, f.at + f.frame.header.total_packet_len as u64)).collect();
    for w in &o.warnings {
        if let StreamWarning::Skipped { at, len } = w {
            iv.push((*at, at + len));
        }
    }
    iv.sort();
    let mut end = 0u64;
    for (a, b) in iv {
        assert!(a <= end && a + 7 >= end, "interval {a}..{b} after {end}: gap or overlap");
        end = end.max(b);
    }
    assert_eq!(end, total as u64, "bytes unaccounted for at the end");
}

// ---------------------------------------------------------------------------------------------
// Round trips.

fn arb_pt() -> impl Strategy<Value = Pt> {
    (-60f32..60.0, 0f32..80.0, -20f32..20.0, -30f32..30.0, any::<i16>(), any::<i16>())
        .prop_map(|(x, y, z, v, snr, noise)| Pt { x, y, z, v, snr, noise })
}

fn arb_extra() -> impl Strategy<Value = (u32, Vec<u8>)> {
    (prop::sample::select(vec![2u32, 3, 4, 5, 6, 8, 9, 42]), prop::collection::vec(any::<u8>(), 0..120))
}

fn arb_spec() -> impl Strategy<Value = Spec> {
    (prop::collection::vec(arb_pt(), 0..24), any::<bool>(), prop::collection::vec(arb_extra(), 0..3), any::<u8>())
        .prop_map(|(points, side_info, extras, pad)| Spec { side_info, extras, pad, ..Spec::new(0, points) })
}

fn arb_specs() -> impl Strategy<Value = Vec<Spec>> {
    (any::<u32>(), prop::collection::vec(arb_spec(), 1..8)).prop_map(|(first, mut v)| {
        for (i, s) in v.iter_mut().enumerate() {
            s.number = first.wrapping_add(i as u32);
        }
        v
    })
}

fn cfg() -> ProptestConfig {
    ProptestConfig::with_cases(if std::env::var("CI").is_ok() { 64 } else { 512 })
}

proptest! {
    #![proptest_config(cfg())]

    #[test]
    fn round_trip_at_any_chunking(specs in arb_specs(), chunks in prop::collection::vec(1usize..300, 1..10)) {
        let bytes: Vec<u8> = specs.iter().flat_map(encode).collect();
        let o = run_chunked(&bytes, &chunks);
        prop_assert!(o.warnings.is_empty(), "{:?}", o.warnings);
        prop_assert_eq!(o.frames.len(), specs.len());
        let mut at = 0u64;
        for (f, s) in o.frames.iter().zip(&specs) {
            prop_assert_eq!(f.at, at);
            at += encode(s).len() as u64;
            prop_assert_eq!(f.frame.header.frame_number, s.number);
            prop_assert_eq!(f.frame.side_info.is_some(), s.side_info && !s.points.is_empty());
            let want: Vec<Pt> = s.points.iter().map(|p| if f.frame.side_info.is_some() { p.clone() } else { Pt { snr: 0, noise: 0, ..p.clone() } }).collect();
            prop_assert_eq!(pts_of(&f.frame), want);
            prop_assert_eq!(f.frame.skipped.len(), s.extras.len());
        }
    }

    /// Arbitrary bytes: no panic, no frame, every byte reported as skipped.
    #[test]
    fn arbitrary_bytes_give_no_frames(bytes in prop::collection::vec(any::<u8>(), 0..4000), chunks in prop::collection::vec(1usize..500, 1..5)) {
        let o = run_chunked(&bytes, &chunks);
        prop_assert!(o.frames.is_empty());
        prop_assert_eq!(skipped_total(&o), bytes.len() as u64);
    }

    /// Noise, plausible fake headers, whole frames and frames cut anywhere, mixed: no panic;
    /// every whole frame is recovered; every returned point list is one that was encoded
    /// (frames flagged `FrameTailOverwritten` excepted); no byte unaccounted for.
    #[test]
    fn mixed_stream_recovers_whole_frames_and_invents_nothing(
        specs in arb_specs(),
        pieces in prop::collection::vec((0u8..4, prop::collection::vec(any::<u8>(), 0..200), any::<u16>(), any::<u16>()), 0..12),
        chunks in prop::collection::vec(1usize..400, 1..6),
    ) {
        let (bytes, whole) = mixed_stream(&specs, &pieces);
        let encoded: Vec<Vec<Pt>> = specs.iter().map(|s| s.points.clone()).collect();
        let o = run_chunked(&bytes, &chunks);
        let got = numbers(&o);
        for n in &whole {
            prop_assert!(got.contains(n), "whole frame {} lost; got {:?}; {:?}", n, got, o.warnings);
        }
        let flagged: Vec<u64> = o.warnings.iter().filter_map(|w| match w { StreamWarning::FrameTailOverwritten { at, .. } => Some(*at), _ => None }).collect();
        for f in &o.frames {
            let p = pts_of(&f.frame);
            let known = p.is_empty() || encoded.iter().any(|e| same_points(e, &p, f.frame.side_info.is_some()));
            prop_assert!(known || flagged.contains(&f.at), "invented points in frame at {}", f.at);
        }
        assert_tiles(&o, bytes.len());
    }
}

/// The stream of the mixed test and the frame numbers sent whole. A frame cut short is followed,
/// within its declared length, by the next magic word (the port resuming with the next frame
/// after a little noise) or by the end of the stream: noise longer than the rest of a cut frame
/// would be read as its payload, which no check can tell without a checksum (docs/ti-uart.md).
fn mixed_stream(specs: &[Spec], pieces: &[(u8, Vec<u8>, u16, u16)]) -> (Vec<u8>, Vec<u32>) {
    let (mut bytes, mut whole) = (Vec::new(), Vec::new());
    // The last position a magic word may begin at to show that a cut frame was cut.
    let mut deadline: Option<usize> = None;
    for (i, s) in specs.iter().enumerate() {
        let e = encode(s);
        let (kind, noise, a, b) = pieces.get(i).cloned().unwrap_or((0, vec![], 0, 0));
        let room = deadline.map_or(usize::MAX, |d| d.saturating_sub(bytes.len()));
        bytes.extend(&noise[..noise.len().min(room)]);
        deadline = None;
        match kind {
            0 => {
                whole.push(s.number);
                bytes.extend(&e);
            }
            // Cut anywhere after its magic word (cable pulled).
            1 | 3 => {
                let cut = 8 + a as usize % (e.len() - 8);
                deadline = Some(bytes.len() + e.len() - 8);
                bytes.extend(&e[..cut]);
            }
            // A plausible fake header (magic, SDK 3, padded length, few TLVs) on noise.
            _ => {
                bytes.extend(fake_header(a, b));
                bytes.extend(&noise);
            }
        }
    }
    (bytes, whole)
}

fn same_points(encoded: &[Pt], got: &[Pt], with_side: bool) -> bool {
    encoded.len() == got.len()
        && encoded.iter().zip(got).all(|(e, g)| {
            (e.x, e.y, e.z, e.v) == (g.x, g.y, g.z, g.v) && (!with_side || (e.snr, e.noise) == (g.snr, g.noise))
        })
}

/// Magic word, SDK 3.5, a padded length up to 2 KiB and 0 to 3 TLVs; the rest arbitrary.
fn fake_header(a: u16, b: u16) -> Vec<u8> {
    let mut h = MAGIC_WORD.to_vec();
    let len = 64 + 32 * (a as u32 % 62);
    for f in [SDK_3_5, len, AWR1843, b as u32, a as u32, (b % 7) as u32, (a % 4) as u32, 0] {
        h.extend(le(f));
    }
    h
}

#[test]
fn one_byte_at_a_time() {
    let specs: Vec<Spec> = (0..5).map(|i| Spec::new(100 + i, some_points(i as usize * 3, i))).collect();
    let bytes: Vec<u8> = specs.iter().flat_map(encode).collect();
    let o = run_chunked(&bytes, &[1]);
    assert!(o.warnings.is_empty(), "{:?}", o.warnings);
    assert_eq!(numbers(&o), vec![100, 101, 102, 103, 104]);
    for (f, s) in o.frames.iter().zip(&specs) {
        assert_eq!(pts_of(&f.frame), s.points);
    }
}

/// A wrong baud rate gives only noise: it is reported while it lasts, not only at the end.
#[test]
fn long_noise_is_reported_without_waiting_for_a_frame() {
    let mut s = TiUartStream::default();
    let mut first = None;
    for i in 0..100u32 {
        s.push(&[(i % 251) as u8; 100]);
        if let Some(e) = s.next_event() {
            first.get_or_insert((s.pushed(), e));
        }
    }
    let (pushed, e) = first.expect("a warning before the end");
    assert_eq!(pushed, 4100, "reported within the first 4 KiB and a chunk");
    let Event::Warning(w) = e else { panic!("{e:?}") };
    assert_eq!(w, StreamWarning::Skipped { at: 0, len: 4100 });
    assert_eq!(w.to_string(), "byte 0: 4100 bytes in no frame skipped");
}

#[test]
fn leading_noise_and_a_partial_first_frame_are_skipped() {
    let a = encode(&Spec::new(7, some_points(4, 0)));
    let b = encode(&Spec::new(8, some_points(2, 1)));
    let mut bytes = vec![0xAA; 13];
    bytes.extend(&a[50..]); // the port opened mid-frame
    let skipped = bytes.len() as u64;
    bytes.extend(&b);
    let o = run_chunked(&bytes, &[5, 17]);
    assert_eq!(numbers(&o), vec![8]);
    assert_eq!(o.warnings, vec![StreamWarning::Skipped { at: 0, len: skipped }]);
}

// ---------------------------------------------------------------------------------------------
// Corruption.

#[test]
fn corrupted_length_drops_only_that_frame() {
    let specs: Vec<Spec> = (0..3).map(|i| Spec::new(20 + i, some_points(5, i))).collect();
    let enc: Vec<Vec<u8>> = specs.iter().map(encode).collect();
    let mut b = enc[1].clone();
    b[44] ^= 0x10; // the points TLV's length: 80 -> 64
    let bytes = [enc[0].clone(), b.clone(), enc[2].clone()].concat();
    let o = run_chunked(&bytes, &[7, 64, 3]);
    assert_eq!(numbers(&o), vec![20, 22]);
    let at_b = enc[0].len() as u64;
    match &o.warnings[0] {
        StreamWarning::BadFrame { at, frame_number, error } => {
            assert_eq!((*at, *frame_number), (at_b, Some(21)));
            assert!(matches!(error, FrameError::PointCountMismatch { tlv_type: 1, at: 40, len: 64, .. }), "{error}");
        }
        w => panic!("{w:?}"),
    }
    let text =
        format!("byte {at_b}: frame 21 dropped: TLV type 1 at byte 40 has 64 bytes, but numDetectedObj 5 needs 80");
    assert_eq!(o.warnings[0].to_string(), text);
    assert_eq!(o.warnings[1], StreamWarning::Skipped { at: at_b, len: b.len() as u64 });
    let at_c = at_b + b.len() as u64;
    assert_eq!(o.warnings[2], StreamWarning::FramesLost { at: at_c, previous: 20, frame_number: 22, lost: 1 });
    assert_eq!(o.warnings.len(), 3);
    assert_eq!(pts_of(&o.frames[1].frame), specs[2].points);
}

/// Every byte of the header and of the TLV headers, flipped in several ways: the frames before
/// and after are always recovered; the corrupted one is either dropped with a warning or
/// returned with its own points (fields the checks cannot see: frame number, cycles, platform,
/// sub-frame, version minor) or none.
#[test]
fn any_corrupted_structural_byte_is_contained() {
    let mut mid = Spec::new(51, some_points(6, 3));
    mid.extras = vec![(2, vec![9; 40]), (6, vec![1; 24])];
    let (a, c) = (encode(&Spec::new(50, some_points(3, 1))), encode(&Spec::new(52, some_points(4, 2))));
    let b = encode(&mid);
    let mut positions: Vec<usize> = (0..40).collect();
    for t in tlv_header_offsets(&mid) {
        positions.extend(t..t + 8);
    }
    let mut dropped = 0;
    for &pos in &positions {
        for x in [0x01u8, 0x02, 0x10, 0x80, 0xFF] {
            let mut bad = b.clone();
            bad[pos] ^= x;
            let bytes = [a.clone(), bad, c.clone()].concat();
            let o = run(&bytes);
            let n = numbers(&o);
            assert_eq!(n.first(), Some(&50), "byte {pos} ^ {x:#x}: {:?}", o.warnings);
            assert_eq!(o.frames.last().map(|f| f.frame.header.total_packet_len as usize), Some(c.len()));
            assert_eq!(pts_of(&o.frames.last().unwrap().frame), some_points(4, 2));
            assert!(o.frames.len() <= 3);
            if o.frames.len() == 3 {
                let p = pts_of(&o.frames[1].frame);
                assert!(p.is_empty() || same_points(&mid.points, &p, false), "byte {pos} ^ {x:#x}");
            } else {
                dropped += 1;
                // A corrupt magic word makes the frame noise: skipped, never a candidate.
                let bad = o.warnings.iter().any(|w| matches!(w, StreamWarning::BadFrame { .. }));
                assert!(bad || pos < 8, "byte {pos} ^ {x:#x}: {:?}", o.warnings);
            }
            assert_tiles(&o, bytes.len());
        }
    }
    println!("{dropped} of {} structural corruptions dropped the frame", positions.len() * 5);
}

/// SDK 3.x has no checksum: a flipped bit inside a float is not detectable and passes through.
/// Stated here so that nobody relies on it.
#[test]
fn payload_corruption_is_not_detectable() {
    let s = Spec::new(1, some_points(2, 0));
    let mut b = encode(&s);
    b[48 + 2] ^= 0x01; // inside the first point's x
    let o = run(&b);
    assert_eq!(o.frames.len(), 1);
    assert_ne!(pts_of(&o.frames[0].frame)[0].x, s.points[0].x);
}

// ---------------------------------------------------------------------------------------------
// Cut streams.

/// The cable pulled inside frame 4 at every possible byte, the stream resuming with frame 5:
/// frames 1-3 and 5-6 always come out; frame 4 is dropped (cut short), or, cut within its last
/// 7 bytes, returned, flagged when the cut was inside its TLVs. Frame 4 once with 7 points (28
/// bytes of padding) and once with 2 (its TLVs end exactly at its end).
#[test]
fn cable_pulled_mid_frame_then_resume() {
    for n4 in [7, 2] {
        let specs: Vec<Spec> =
            (1..=6).map(|i| Spec::new(i, some_points(if i == 4 { n4 } else { i as usize }, i))).collect();
        let enc: Vec<Vec<u8>> = specs.iter().map(encode).collect();
        let len4 = enc[3].len();
        let tlv_end4 = 40 + 8 + 16 * n4 + 8 + 4 * n4;
        let at4 = enc[..3].concat().len();
        for cut in 1..len4 {
            let bytes = [enc[..3].concat(), enc[3][..cut].to_vec(), enc[4..].concat()].concat();
            let o = run_chunked(&bytes, &[cut.max(3), 11]);
            let n = numbers(&o);
            assert_eq!(&n[..3], &[1, 2, 3], "cut at {cut}");
            assert_eq!(&n[n.len() - 2..], &[5, 6], "cut at {cut}: {:?}", o.warnings);
            let overwritten =
                o.warnings.iter().any(|w| matches!(w, StreamWarning::FrameTailOverwritten { frame_number: 4, .. }));
            if n.contains(&4) {
                assert!(cut > len4 - 8, "cut at {cut}: frame 4 returned");
                assert_eq!(overwritten, cut < tlv_end4, "cut at {cut}");
            } else {
                let cut_short = o.warnings.iter().any(|w| match w {
                    StreamWarning::BadFrame { at, frame_number, error: FrameError::CutShort { len } } => {
                        *at == at4 as u64 && *len == cut && (cut < 24 || *frame_number == Some(4))
                    }
                    _ => false,
                });
                assert!(cut_short || cut < 8, "cut at {cut}: {:?}", o.warnings);
                let at5 = (at4 + cut) as u64;
                let lost = StreamWarning::FramesLost { at: at5, previous: 3, frame_number: 5, lost: 1 };
                assert!(o.warnings.contains(&lost));
            }
            assert_tiles(&o, bytes.len());
        }
    }
}

#[test]
fn radar_restart_after_a_cut_warns_out_of_order() {
    let a: Vec<u8> = (10..13).flat_map(|i| encode(&Spec::new(i, some_points(2, i)))).collect();
    let cut = encode(&Spec::new(13, some_points(9, 0)));
    let b: Vec<u8> = (1..3).flat_map(|i| encode(&Spec::new(i, some_points(2, i)))).collect();
    let bytes = [a, cut[..77].to_vec(), b].concat();
    let o = run_chunked(&bytes, &[64]);
    assert_eq!(numbers(&o), vec![10, 11, 12, 1, 2]);
    assert!(o.warnings.iter().any(|w| matches!(w, StreamWarning::OutOfOrder { previous: 12, frame_number: 1, .. })));
}

#[test]
fn stream_ending_mid_frame_is_reported() {
    let a = encode(&Spec::new(1, some_points(3, 0)));
    let b = encode(&Spec::new(2, some_points(3, 0)));
    let bytes = [a.clone(), b[..100].to_vec()].concat();
    let o = run(&bytes);
    assert_eq!(numbers(&o), vec![1]);
    let at = a.len() as u64;
    assert_eq!(
        o.warnings,
        vec![
            StreamWarning::BadFrame { at, frame_number: Some(2), error: FrameError::StreamEnded { have: 100 } },
            StreamWarning::Skipped { at, len: 100 },
        ]
    );
}

// ---------------------------------------------------------------------------------------------
// Frame numbers.

#[test]
fn gaps_and_out_of_order_frame_numbers_are_warned() {
    let order = [5u32, 6, 9, 7, 7, 8];
    let enc: Vec<Vec<u8>> = order.iter().map(|&n| encode(&Spec::new(n, some_points(1, n)))).collect();
    let at = |i: usize| enc[..i].iter().map(|e| e.len() as u64).sum::<u64>();
    let o = run(&enc.concat());
    assert_eq!(numbers(&o), order.to_vec());
    assert_eq!(
        o.warnings,
        vec![
            StreamWarning::FramesLost { at: at(2), previous: 6, frame_number: 9, lost: 2 },
            StreamWarning::OutOfOrder { at: at(3), previous: 9, frame_number: 7 },
            StreamWarning::OutOfOrder { at: at(4), previous: 7, frame_number: 7 },
        ]
    );
}

#[test]
fn frame_number_wrap_and_sub_frames_are_in_order() {
    let mut specs = [Spec::new(u32::MAX, vec![]), Spec::new(0, vec![]), Spec::new(0, vec![]), Spec::new(1, vec![])];
    specs[2].sub_frame = 1;
    let o = run(&specs.iter().flat_map(encode).collect::<Vec<u8>>());
    assert_eq!(o.frames.len(), 4);
    assert!(o.warnings.is_empty(), "{:?}", o.warnings);
}

// ---------------------------------------------------------------------------------------------
// Header checks.

fn first_error(bytes: &[u8]) -> FrameError {
    run(bytes)
        .warnings
        .into_iter()
        .find_map(|w| if let StreamWarning::BadFrame { error, .. } = w { Some(error) } else { None })
        .expect("a bad frame")
}

#[test]
fn sdk_2_frames_are_rejected_with_a_typed_error() {
    let s = Spec { version: 0x0201_0004, ..Spec::new(3, some_points(2, 0)) };
    let e = first_error(&encode(&s));
    assert_eq!(e, FrameError::UnsupportedSdk { version: 0x0201_0004 });
    assert!(e.to_string().contains("SDK 2.1.0"), "{e}");
}

#[test]
fn implausible_packet_lengths_are_rejected() {
    let good = encode(&Spec::new(3, some_points(2, 0)));
    let with_len = |len: u32| {
        let mut b = good.clone();
        b[12..16].copy_from_slice(&le(len));
        b
    };
    assert!(matches!(first_error(&with_len(1 << 20)), FrameError::PacketTooLong { .. }));
    assert!(matches!(first_error(&with_len(good.len() as u32 + 1)), FrameError::NotPadded { .. }));
    assert!(matches!(first_error(&with_len(32)), FrameError::PacketTooShort { .. }));
    let mut more_tlvs = good.clone();
    more_tlvs[32] = 3; // numTLVs 2 -> 3: the third is read from the padding
    assert!(matches!(
        first_error(&more_tlvs),
        FrameError::BadTlvType { .. } | FrameError::TlvHeaderOverrun { .. } | FrameError::TlvOverrun { .. }
    ));
    assert_eq!(parse_frame(&good[..30], 1 << 17), Err(FrameError::Truncated { have: 30, need: 40 }));
    assert_eq!(parse_frame(&good[1..], 1 << 17), Err(FrameError::NoMagic));
}

#[test]
fn heat_maps_and_stats_are_skipped_by_length() {
    let mut s = Spec::new(4, some_points(3, 0));
    s.extras = vec![(2, vec![7; 512]), (5, vec![8; 2048]), (6, vec![0; 24]), (9, vec![0; 28])];
    let f = parse_frame(&encode(&s), 1 << 17).unwrap();
    assert_eq!(pts_of(&f), s.points);
    let skipped: Vec<(u32, u32)> = f.skipped.iter().map(|t| (t.tlv_type, t.len)).collect();
    assert_eq!(skipped, vec![(2, 512), (5, 2048), (6, 24), (9, 28)]);
}

#[test]
fn a_frame_without_a_point_list_is_warned() {
    let mut b = encode(&Spec::new(4, vec![]));
    b[28..32].copy_from_slice(&le(5)); // numDetectedObj 5, but no TLVs
    let o = run(&b);
    assert_eq!(o.frames.len(), 1);
    assert!(o.frames[0].frame.points.is_empty() && !o.frames[0].frame.has_point_list);
    assert_eq!(o.warnings, vec![StreamWarning::PointListMissing { at: 0, frame_number: 4, num_detected_obj: 5 }]);
}

// ---------------------------------------------------------------------------------------------
// Conventions: axes, Doppler sign, intensity.

#[test]
fn ti_axes_map_to_x_forward_y_left_z_up() {
    // TI: x right, y boresight, z up.
    assert_eq!(ti_to_radar(0.0, 1.0, 0.0), Vector3::new(1.0, 0.0, 0.0), "boresight is our x");
    assert_eq!(ti_to_radar(1.0, 0.0, 0.0), Vector3::new(0.0, -1.0, 0.0), "TI right is our -y");
    assert_eq!(ti_to_radar(0.0, 0.0, 1.0), Vector3::new(0.0, 0.0, 1.0), "up stays up");
    let m = nalgebra::Matrix3::from_columns(&[
        ti_to_radar(1.0, 0.0, 0.0),
        ti_to_radar(0.0, 1.0, 0.0),
        ti_to_radar(0.0, 0.0, 1.0),
    ]);
    assert!((m.determinant() - 1.0).abs() < 1e-12, "a rotation, not a reflection");
    assert!((m.transpose() * m - nalgebra::Matrix3::identity()).norm() < 1e-12);
}

/// A radar moving along its boresight at 1.5 m/s past static points: TI reports the radial
/// velocity (negative when approaching); the scan's Doppler must be -u . v_R (docs/conventions.md).
#[test]
fn doppler_sign_and_intensity_follow_the_conventions() {
    let v_ti = Vector3::new(0.0f64, 1.5, 0.0); // forward is TI y
    let targets = [(1.0f32, 4.0f32, 0.5f32), (-2.0, 3.0, -0.3), (0.0, 6.0, 0.0)];
    let points = targets
        .iter()
        .map(|&(x, y, z)| {
            let u = Vector3::new(x as f64, y as f64, z as f64).normalize();
            let radial = -u.dot(&v_ti) as f32; // range rate of a static point
            Pt { x, y, z, v: radial, snr: 123, noise: -50 }
        })
        .collect();
    let f = parse_frame(&encode(&Spec::new(1, points)), 1 << 17).unwrap();
    let scan = f.to_scan(Time(42));
    assert_eq!(scan.t, Time(42));
    let v_r = Vector3::new(1.5, 0.0, 0.0);
    for p in &scan.points {
        let u = p.position.normalize();
        assert!((p.doppler - (-u.dot(&v_r))).abs() < 1e-6, "{} vs {}", p.doppler, -u.dot(&v_r));
        assert!(p.doppler < 0.0, "approaching points have negative Doppler");
        assert_eq!(p.intensity, Some(12.3));
    }
    let no_side = parse_frame(&encode(&Spec { side_info: false, ..Spec::new(1, some_points(2, 0)) }), 1 << 17).unwrap();
    assert!(no_side.to_scan(Time(0)).points.iter().all(|p| p.intensity.is_none()));
}

#[test]
fn non_finite_points_are_left_out_of_the_scan() {
    let mut pts = some_points(3, 0);
    pts[1].y = f32::NAN;
    let f = parse_frame(&encode(&Spec::new(1, pts)), 1 << 17).unwrap();
    assert_eq!(f.non_finite_points(), 1);
    let scan = f.to_scan(Time(0));
    assert_eq!(scan.points.len(), 2);
    assert_eq!(scan.points[1].position, ti_to_radar(-1.0, 3.0, 0.5));
}

// ---------------------------------------------------------------------------------------------
// Receive times.

#[test]
fn receive_time_is_that_of_the_first_byte_minus_the_latency() {
    let a = encode(&Spec::new(1, some_points(4, 0)));
    let b = encode(&Spec::new(2, some_points(4, 0)));
    let bytes = [a.clone(), b.clone()].concat();
    let split = a.len() + 10; // b's first 10 bytes arrive with a
    let t1 = Time(1_000_000_000);
    let t2 = Time(1_050_000_000);
    for baud in [None, Some(921_600)] {
        let mut s = TiUartStream::new(StreamConfig { baud, ..StreamConfig::default() });
        s.push_received(&bytes[..split], t1);
        s.push_received(&bytes[split..], t2);
        let frames: Vec<ReceivedFrame> = std::iter::from_fn(|| s.next_event())
            .filter_map(|e| if let Event::Frame(f) = e { Some(f) } else { None })
            .collect();
        assert_eq!(frames.len(), 2);
        let byte_ns = baud.map_or(0.0, |b| 1e10 / b as f64);
        // Each first byte arrived (bytes after it in its chunk) byte-times before the chunk's time.
        let expect = |t: Time, later: usize| Time(t.0 - (later as f64 * byte_ns).round() as i64);
        assert_eq!(frames[0].received, Some(expect(t1, split - 1)));
        assert_eq!(frames[1].received, Some(expect(t1, 9)));
        let scan = frames[1].scan(20_000_000).unwrap();
        assert_eq!(scan.t, Time(expect(t1, 9).0 - 20_000_000));
    }
    let mut s = TiUartStream::default();
    s.push(&a);
    let Some(Event::Frame(f)) = s.next_event() else { panic!() };
    assert_eq!((f.received, f.scan(0)), (None, None));
}

// ---------------------------------------------------------------------------------------------
// Capture files.

#[test]
fn capture_file_stamps_from_the_frame_period() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("capture.dat");
    let mut bytes = vec![0x55; 33];
    for n in [7u32, 8, 10] {
        bytes.extend(encode(&Spec::new(n, some_points(n as usize, n))));
    }
    let cut = encode(&Spec::new(11, some_points(5, 0)));
    bytes.extend(&cut[..60]);
    let mut nan = some_points(3, 0);
    nan[0].z = f32::INFINITY;
    bytes.extend(encode(&Spec::new(12, nan)));
    bytes.extend(encode(&Spec::new(1, some_points(2, 0)))); // radar restarted
    std::fs::write(&p, &bytes).unwrap();
    let mut opts = CaptureOptions::new(100_000_000);
    opts.start = Time(5_000_000_000);
    let mut r = TiCaptureReader::open(&p, &opts).unwrap();
    let scans: Vec<sensors::RadarScan> = (&mut r).map(|s| s.unwrap()).collect();
    let t: Vec<i64> = scans.iter().map(|s| (s.t.0 - 5_000_000_000) / 1_000_000).collect();
    assert_eq!(t, vec![0, 100, 300, 500, 600], "ms after start: 7, 8, 10, 12, then the restart");
    assert_eq!(scans.iter().map(|s| s.points.len()).collect::<Vec<_>>(), vec![7, 8, 10, 2, 2]);
    let rep = r.report();
    assert_eq!((rep.bytes, rep.frames, rep.radar_points), (bytes.len() as u64, 5, 29));
    assert_eq!((rep.bad_frames, rep.frames_lost, rep.out_of_order, rep.non_finite_points_skipped), (1, 2, 1, 1));
    assert_eq!(rep.bytes_skipped, 33 + 60);
}

#[test]
fn capture_options_are_checked() {
    let e = TiCaptureReader::new(&[][..], "x.dat", &CaptureOptions::new(0)).err().unwrap();
    assert!(e.to_string().contains("not positive"), "{e}");
}

// ---------------------------------------------------------------------------------------------
// The real recording's scans, re-encoded as the demo would have sent them, and the parser's speed.

#[test]
fn ti_recording_scans_survive_the_uart_round_trip() {
    let bag = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/data/ti-mmwave-demo/ti_mmwave_rospkg_demo.bag");
    if !bag.is_file() {
        println!("skipped: {} not found", bag.display());
        return;
    }
    let r = sensors::io::Ros1BagReader::open(&bag, &sensors::io::RosReadOptions::default()).unwrap();
    let scans: Vec<sensors::RadarScan> =
        r.filter_map(|r| if let Ok(sensors::Record::Radar(s)) = r { Some(s) } else { None }).collect();
    // Ours (x forward, y left, z up) back to TI's (x right, y forward, z up); SNR in 0.1 dB.
    let specs: Vec<Spec> = scans
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let pts = s
                .points
                .iter()
                .map(|p| Pt {
                    x: -p.position.y as f32,
                    y: p.position.x as f32,
                    z: p.position.z as f32,
                    v: p.doppler as f32,
                    snr: (p.intensity.unwrap_or(0.0) * 10.0).round() as i16,
                    noise: 0,
                })
                .collect();
            Spec::new(i as u32, pts)
        })
        .collect();
    let bytes: Vec<u8> = specs.iter().flat_map(encode).collect();
    let o = run_chunked(&bytes, &[4095, 1, 333, 64]);
    assert!(o.warnings.is_empty());
    assert_eq!(o.frames.len(), scans.len());
    let mut worst = 0.0f64;
    for (f, s) in o.frames.iter().zip(&scans) {
        let got = f.frame.to_scan(s.t);
        assert_eq!(got.points.len(), s.points.len());
        for (g, w) in got.points.iter().zip(&s.points) {
            worst = worst.max((g.position - w.position).norm()).max((g.doppler - w.doppler).abs());
            assert!((g.intensity.unwrap() - w.intensity.unwrap_or(0.0)).abs() <= 0.05 + 1e-9);
        }
    }
    assert!(worst < 1e-5, "{worst}");
    let n_points: usize = scans.iter().map(|s| s.points.len()).sum();
    // Speed: the whole recording's bytes, parsed ten times.
    let t0 = std::time::Instant::now();
    for _ in 0..10 {
        assert_eq!(run_chunked(&bytes, &[4096]).frames.len(), scans.len());
    }
    let mb_s = 10.0 * bytes.len() as f64 / t0.elapsed().as_secs_f64() / 1e6;
    println!(
        "{} scans, {n_points} points, {} bytes as UART frames; worst difference {worst:.2e}; parsed at {mb_s:.0} MB/s \
         (the port carries 0.092 MB/s)",
        scans.len(),
        bytes.len()
    );
}
