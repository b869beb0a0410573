//! ROS 1 bags and MCAP files written by our writers with the real layouts, read back;
//! the same content from a directory, a bag and an MCAP file gives identical streams.

use crate::common::*;
use sensors::io::pointcloud2::*;
use sensors::io::ros::msgs::{encode_header, encode_pointcloud2, Header, MsgKind};
use sensors::io::ros::wire::{Dialect, Encoder};
use sensors::io::*;
use sensors::{Record, Time};
use std::path::Path;

fn write_bag(path: &Path, recs: &[Record], o: &RosWriteOptions) {
    let mut w = Ros1BagWriter::create(path, o).unwrap();
    recs.iter().for_each(|r| w.write(r).unwrap());
    w.finish().unwrap();
}

fn write_mcap(path: &Path, recs: &[Record], o: &RosWriteOptions) {
    let mut w = McapWriter::create(path, o).unwrap();
    recs.iter().for_each(|r| w.write(r).unwrap());
    w.finish().unwrap();
}

#[test]
fn directory_bag_and_mcap_give_identical_streams() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let mut dw = DatasetWriter::create(d.path().join("dir"), &DatasetWriteOptions { intensity: true }).unwrap();
    recs.iter().for_each(|r| dw.write(r).unwrap());
    dw.finish().unwrap();
    let o = RosWriteOptions::default();
    write_bag(&d.path().join("a.bag"), &recs, &o);
    write_mcap(&d.path().join("a.mcap"), &recs, &o);
    let ro = RosReadOptions::default();
    let from_dir = collect(open_recording(d.path().join("dir"), &ro).unwrap());
    let mut bag = Ros1BagReader::open(d.path().join("a.bag"), &ro).unwrap();
    assert_eq!(bag.selected_topics(), ("/imu", "/radar/points", Some("/ground_truth/pose"), None));
    let from_bag = collect(&mut bag);
    let from_mcap = collect(open_recording(d.path().join("a.mcap"), &ro).unwrap());
    assert_same(&from_dir, &recs);
    assert_same(&from_bag, &recs);
    assert_same(&from_mcap, &recs);
    assert!(bag.report().warnings.is_empty(), "{:?}", bag.report().warnings);
}

#[test]
fn bag_is_readable_by_the_rosbag_crate() {
    use rosbag::{ChunkRecord, IndexRecord, MessageRecord, RosBag};
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("x.bag");
    write_bag(&p, &sample_records(), &RosWriteOptions::default());
    let bag = RosBag::new(&p).unwrap();
    let (mut msgs, mut conns) = (0, 0);
    for c in bag.chunk_records() {
        if let ChunkRecord::Chunk(c) = c.unwrap() {
            for m in c.messages() {
                match m.unwrap() {
                    MessageRecord::MessageData(_) => msgs += 1,
                    MessageRecord::Connection(c) => {
                        assert!(MsgKind::from_type_name(c.tp).is_some());
                        conns += 1;
                    }
                }
            }
        }
    }
    let mut index_conns = 0;
    let mut chunk_infos = 0;
    for r in bag.index_records() {
        match r.unwrap() {
            IndexRecord::Connection(_) => index_conns += 1,
            IndexRecord::ChunkInfo(_) => chunk_infos += 1,
            _ => {}
        }
    }
    assert_eq!(msgs, 200 + 10 + 50 + 50);
    assert!(conns >= 4 && index_conns == 4 && chunk_infos >= 1);
}

fn ti_options() -> RosWriteOptions {
    RosWriteOptions {
        cloud_layout: CloudLayout::TiMmwave,
        zero_cloud_stamps: true,
        trigger_topic: Some("/mmWaveDataHdl/trigger".into()),
        radar_frame: RadarFrame::XRightYForwardZUp,
        ..Default::default()
    }
}

#[test]
fn ti_driver_quirks_zero_stamps_trigger_and_frame() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let (bag, mc) = (d.path().join("ti.bag"), d.path().join("ti.mcap"));
    write_bag(&bag, &recs, &ti_options());
    write_mcap(&mc, &recs, &ti_options());
    // Our writer stamps each trigger with its own scan's time (not the driver's one-frame lag).
    let ro = RosReadOptions {
        radar_frame: RadarFrame::XRightYForwardZUp,
        trigger_frame: TriggerFrame::Latest,
        ..Default::default()
    };
    // Auto stamp source: zero stamps and a trigger topic -> trigger times, reported.
    let mut r = Ros1BagReader::open(&bag, &ro).unwrap();
    assert_same(&collect(&mut r), &recs);
    assert!(r
        .report()
        .warnings
        .iter()
        .any(|w| matches!(w, Warning::StampSourceChosen { source, .. } if source == "Trigger")));
    let mut m = McapReader::open(&mc, &ro).unwrap();
    assert_same(&collect(&mut m), &recs);
    // The auto trigger frame sees the ti_mmwave_rospkg signature: each cloud takes the trigger
    // before the latest, the first (with no such trigger) is skipped, and the choice is reported.
    for reader in [
        Box::new(
            Ros1BagReader::open(&bag, &RosReadOptions { trigger_frame: TriggerFrame::Auto, ..ro.clone() }).unwrap(),
        ) as Box<dyn RecordReader>,
        Box::new(McapReader::open(&mc, &RosReadOptions { trigger_frame: TriggerFrame::Auto, ..ro.clone() }).unwrap()),
    ] {
        let mut reader = reader;
        let scans = |v: &[Record]| -> Vec<sensors::RadarScan> {
            v.iter().filter_map(|r| if let Record::Radar(s) = r { Some(s.clone()) } else { None }).collect()
        };
        let (got, want) = (scans(&collect(&mut reader)), scans(&recs));
        assert_eq!(got.len(), want.len() - 1);
        for (g, w) in got.iter().zip(&want) {
            assert_eq!(g.t, w.t);
        }
        assert_eq!(got[0].points, want[1].points);
        let rep = reader.report();
        assert_eq!(rep.scans_without_trigger, 1);
        assert!(rep
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::TriggerFrameChosen { frame, .. } if frame == "Previous")));
    }
    // Record time gives the same (the writer records at the scan time).
    let ro2 = RosReadOptions { radar_stamp: StampSource::RecordTime, ..ro.clone() };
    assert_same(&collect(Ros1BagReader::open(&bag, &ro2).unwrap()), &recs);
    // Header stamps forced: a clear error naming the message.
    let ro3 = RosReadOptions { radar_stamp: StampSource::Header, ..ro.clone() };
    let e = first_error(Ros1BagReader::open(&bag, &ro3).unwrap());
    assert!(matches!(&e.location, Location::Message { topic, .. } if topic == "/radar/points"), "{e}");
    // Wrong frame convention: points differ.
    let wrong = collect(Ros1BagReader::open(&bag, &RosReadOptions::default()).unwrap());
    assert_ne!(wrong, recs);
}

#[test]
fn ti_layout_fields_offsets_and_step() {
    let scan = match &sample_records().into_iter().find(|r| matches!(r, Record::Radar(_))).unwrap() {
        Record::Radar(s) => s.clone(),
        _ => unreachable!(),
    };
    let c = build_cloud(Header::default(), &scan.points, CloudLayout::TiMmwave);
    let f: Vec<(&str, u32)> = c.fields.iter().map(|f| (f.name.as_str(), f.offset)).collect();
    assert_eq!(f, vec![("x", 0), ("y", 4), ("z", 8), ("intensity", 16), ("velocity", 20)]);
    assert_eq!((c.point_step, c.row_step, c.data.len()), (32, 160, 160));
    assert_eq!(c.radar_points(&FieldNames::default()).unwrap().points, scan.points);
}

/// A cloud with two points of one datatype, endianness and row padding.
fn typed_cloud(dt: u8, big: bool, vals: &[[f64; 4]]) -> PointCloud2 {
    let size = match dt {
        INT8 | UINT8 => 1,
        INT16 | UINT16 => 2,
        FLOAT64 => 8,
        _ => 4,
    };
    let names = ["x", "y", "z", "doppler"];
    let fields = names
        .iter()
        .enumerate()
        .map(|(i, n)| PointField { name: n.to_string(), offset: (i * size) as u32, datatype: dt, count: 1 })
        .collect();
    let step = 4 * size + 3; // odd padding
    let row = step * vals.len() + 5;
    let mut data = vec![0u8; row * 2];
    for r in 0..2 {
        for (i, v) in vals.iter().enumerate() {
            for (k, x) in v.iter().enumerate() {
                let at = r * row + i * step + k * size;
                let b: Vec<u8> = match dt {
                    INT8 => vec![*x as i8 as u8],
                    UINT8 => vec![*x as u8],
                    INT16 => {
                        if big {
                            (*x as i16).to_be_bytes().to_vec()
                        } else {
                            (*x as i16).to_le_bytes().to_vec()
                        }
                    }
                    UINT16 => {
                        if big {
                            (*x as u16).to_be_bytes().to_vec()
                        } else {
                            (*x as u16).to_le_bytes().to_vec()
                        }
                    }
                    INT32 => {
                        if big {
                            (*x as i32).to_be_bytes().to_vec()
                        } else {
                            (*x as i32).to_le_bytes().to_vec()
                        }
                    }
                    UINT32 => {
                        if big {
                            (*x as u32).to_be_bytes().to_vec()
                        } else {
                            (*x as u32).to_le_bytes().to_vec()
                        }
                    }
                    FLOAT32 => {
                        if big {
                            (*x as f32).to_be_bytes().to_vec()
                        } else {
                            (*x as f32).to_le_bytes().to_vec()
                        }
                    }
                    _ => {
                        if big {
                            x.to_be_bytes().to_vec()
                        } else {
                            x.to_le_bytes().to_vec()
                        }
                    }
                };
                data[at..at + size].copy_from_slice(&b);
            }
        }
    }
    PointCloud2 {
        header: Header::default(),
        height: 2,
        width: vals.len() as u32,
        fields,
        is_bigendian: big,
        point_step: step as u32,
        row_step: row as u32,
        data,
        is_dense: false,
    }
}

#[test]
fn pointcloud2_every_datatype_endianness_and_rows() {
    let vals = [[1.0, 2.0, 3.0, 4.0], [5.0, 6.0, 7.0, 8.0]];
    for dt in [INT8, UINT8, INT16, UINT16, INT32, UINT32, FLOAT32, FLOAT64] {
        for big in [false, true] {
            let c = typed_cloud(dt, big, &vals);
            let p = c.radar_points(&FieldNames::default()).unwrap();
            assert_eq!(p.points.len(), 4, "dt {dt} big {big}");
            assert_eq!(p.points[3].position.x, 5.0);
            assert_eq!(p.points[3].doppler, 8.0);
            assert_eq!(p.points[0].intensity, None);
        }
    }
    let mut c = typed_cloud(INT16, false, &vals);
    c.fields[3].datatype = INT8;
    c.fields[3].name = "v_doppler".into();
    assert!(c.radar_points(&FieldNames::default()).is_ok());
    c.fields[3].name = "radial_speed".into();
    let e = c.radar_points(&FieldNames::default()).unwrap_err();
    assert!(
        matches!(&e, PointCloudError::NoDopplerField { fields } if fields.iter().any(|f| f == "radial_speed")),
        "{e}"
    );
    assert!(e.to_string().contains("no Doppler field") && e.to_string().contains("radial_speed"), "{e}");
    assert!(c.radar_points(&FieldNames { doppler: Some("radial_speed".into()), intensity: None }).is_ok());
    c.data.truncate(10);
    assert!(c.radar_points(&FieldNames { doppler: Some("radial_speed".into()), intensity: None }).is_err());
}

#[test]
fn nan_points_are_skipped_and_counted() {
    let c =
        typed_cloud(FLOAT32, false, &[[f64::NAN, 0.0, 0.0, 1.0], [1.0, 1.0, 1.0, f64::INFINITY], [1.0, 2.0, 3.0, 0.5]]);
    let p = c.radar_points(&FieldNames::default()).unwrap();
    assert_eq!((p.points.len(), p.non_finite_skipped), (2, 4));
    // Through a bag: counted in the report.
    let d = tempfile::tempdir().unwrap();
    let path = d.path().join("nan.bag");
    let mut w = Ros1BagWriter::create(&path, &RosWriteOptions::default()).unwrap();
    w.write(&sample_records()[0]).unwrap();
    let mut e = Encoder::new(Dialect::Ros1);
    let mut c = c;
    c.header.stamp = Time(T0 + 1_000_000);
    encode_pointcloud2(&mut e, &c);
    w.write_message("/radar/points", MsgKind::PointCloud2, Time(T0 + 1_000_000), &e.buf).unwrap();
    w.finish().unwrap();
    let mut r = Ros1BagReader::open(&path, &RosReadOptions::default()).unwrap();
    let recs = collect(&mut r);
    assert_eq!(recs.len(), 2);
    assert_eq!(r.report().non_finite_points_skipped, 4);
}

#[test]
fn imu_time_offset_and_options() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.bag");
    write_bag(&p, &recs, &RosWriteOptions::default());
    let ro = RosReadOptions { imu_time_offset_ns: -2_000_000, ground_truth: false, ..Default::default() };
    let out = collect(Ros1BagReader::open(&p, &ro).unwrap());
    let first_imu = out.iter().find(|r| matches!(r, Record::Imu(_))).unwrap();
    assert_eq!(first_imu.time(), Time(T0 - 2_000_000));
    assert!(!out.iter().any(|r| matches!(r, Record::GroundTruth(_))));
}

#[test]
fn topic_selection_errors_list_candidates() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("two.bag");
    let mut w = Ros1BagWriter::create(&p, &RosWriteOptions::default()).unwrap();
    for r in sample_records().iter().take(5) {
        w.write(r).unwrap();
    }
    let mut e = Encoder::new(Dialect::Ros1);
    encode_header(&mut e, &Header::default());
    // A second cloud topic, and a Header message on it is the wrong type for a cloud.
    let c = build_cloud(Header { stamp: Time(T0), ..Default::default() }, &[], CloudLayout::Plain);
    let mut ce = Encoder::new(Dialect::Ros1);
    encode_pointcloud2(&mut ce, &c);
    w.write_message("/radar2", MsgKind::PointCloud2, Time(T0), &ce.buf).unwrap();
    w.write_message("/trigger", MsgKind::Header, Time(T0), &e.buf).unwrap();
    w.finish().unwrap();
    let e = Ros1BagReader::open(&p, &RosReadOptions::default()).err().unwrap();
    let s = e.to_string();
    assert!(
        s.contains("several sensor_msgs/PointCloud2") && s.contains("/radar2") && s.contains("/radar/points"),
        "{s}"
    );
    let wrong = RosReadOptions { radar_topic: Some("/trigger".into()), ..Default::default() };
    let e = Ros1BagReader::open(&p, &wrong).err().unwrap();
    assert!(matches!(*e.kind, ReadErrorKind::WrongType { .. }), "{e}");
    let missing = RosReadOptions { imu_topic: Some("/nope".into()), ..Default::default() };
    assert!(Ros1BagReader::open(&p, &missing).err().unwrap().to_string().contains("/nope"));
    let ok = RosReadOptions { radar_topic: Some("/radar2".into()), ..Default::default() };
    assert!(Ros1BagReader::open(&p, &ok).is_ok());
}

#[test]
fn truncated_and_corrupt_containers_give_errors() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let (bag, mc) = (d.path().join("a.bag"), d.path().join("a.mcap"));
    write_bag(&bag, &recs, &RosWriteOptions::default());
    write_mcap(&mc, &recs, &RosWriteOptions::default());
    for (path, is_bag) in [(&bag, true), (&mc, false)] {
        let bytes = std::fs::read(path).unwrap();
        let n = bytes.len();
        let t = d.path().join(if is_bag { "t.bag" } else { "t.mcap" });
        for cut in [10, 100, 4200, n / 3, n / 2, n - 100, n - 1] {
            std::fs::write(&t, &bytes[..cut]).unwrap();
            let res = open_recording(&t, &RosReadOptions::default());
            if let Ok(r) = res {
                let v: Vec<_> = r.collect();
                assert!(v.iter().any(|r| r.is_err()) || v.len() < recs.len() || !is_bag || cut >= n - 100, "cut {cut}");
                if let Some(Err(e)) = v.last() {
                    assert!(e.path == t, "{e}");
                }
            }
        }
        // Flipped bytes in the middle: an error or fewer records, never a panic.
        let mut b = bytes.clone();
        for i in (n / 4..n / 4 + 64).step_by(3) {
            b[i] ^= 0xA5;
        }
        std::fs::write(&t, &b).unwrap();
        if let Ok(r) = open_recording(&t, &RosReadOptions::default()) {
            let _ = r.count();
        }
    }
    // A bag cut mid-chunk says so, with the byte offset.
    let bytes = std::fs::read(&bag).unwrap();
    std::fs::write(d.path().join("c.bag"), &bytes[..bytes.len() / 2]).unwrap();
    let e = match Ros1BagReader::open(d.path().join("c.bag"), &RosReadOptions::default()) {
        Err(e) => e,
        Ok(r) => first_error(r),
    };
    assert!(matches!(*e.kind, ReadErrorKind::Truncated(_)) && matches!(e.location, Location::Byte(_)), "{e}");
    std::fs::write(d.path().join("m.bag"), b"not a bag at all").unwrap();
    let e = Ros1BagReader::open(d.path().join("m.bag"), &RosReadOptions::default()).err().unwrap();
    assert!(e.to_string().contains("bad magic"), "{e}");
}

#[test]
fn unindexed_bag_is_scanned_for_topics() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.bag");
    let recs = sample_records();
    write_bag(&p, &recs, &RosWriteOptions::default());
    // Zero index_pos as if the recorder had been killed, and drop the index section.
    let mut b = std::fs::read(&p).unwrap();
    let at = b.windows(10).position(|w| w == b"index_pos=").unwrap() + 10;
    let index_pos = u64::from_le_bytes(b[at..at + 8].try_into().unwrap()) as usize;
    b.truncate(index_pos);
    b[at..at + 8].copy_from_slice(&0u64.to_le_bytes());
    std::fs::write(&p, &b).unwrap();
    assert_same(&collect(Ros1BagReader::open(&p, &RosReadOptions::default()).unwrap()), &recs);
}

/// Converts flight-a to a bag and an MCAP file and reads them back: same stream, and timings.
#[test]
fn flight_a_through_bag_and_mcap() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/flight-a");
    if !dir.is_dir() {
        println!("note: {} is missing; skipping", dir.display());
        return;
    }
    let t = std::time::Instant::now();
    let recs = collect(DatasetReader::open(&dir, &DatasetReadOptions::default()).unwrap());
    let t_dir = t.elapsed();
    // Clouds are float32: compare against the f32-rounded directory stream.
    let rounded: Vec<Record> = recs
        .iter()
        .map(|r| match r {
            Record::Radar(s) => {
                let mut s = s.clone();
                for p in &mut s.points {
                    p.position = p.position.map(|v| v as f32 as f64);
                    p.doppler = p.doppler as f32 as f64;
                    p.intensity = p.intensity.map(|v| v as f32 as f64);
                }
                Record::Radar(s)
            }
            r => r.clone(),
        })
        .collect();
    let d = tempfile::tempdir().unwrap();
    let o = RosWriteOptions { zero_cloud_stamps: true, trigger_topic: Some("/trigger".into()), ..Default::default() };
    let (bag, mc) = (d.path().join("f.bag"), d.path().join("f.mcap"));
    let t = std::time::Instant::now();
    write_bag(&bag, &recs, &o);
    write_mcap(&mc, &recs, &o);
    let t_write = t.elapsed();
    let t = std::time::Instant::now();
    // Our writer's triggers carry their own scan's time (no driver lag): the latest trigger.
    let ro = RosReadOptions { trigger_frame: TriggerFrame::Latest, ..Default::default() };
    let from_bag = collect(Ros1BagReader::open(&bag, &ro).unwrap());
    let t_bag = t.elapsed();
    let t = std::time::Instant::now();
    let from_mcap = collect(McapReader::open(&mc, &ro).unwrap());
    let t_mcap = t.elapsed();
    assert_same(&from_bag, &rounded);
    assert_same(&from_mcap, &rounded);
    let size = |p: &Path| std::fs::metadata(p).unwrap().len();
    println!(
        "flight-a: {} records; read dir {t_dir:?}, write bag+mcap {t_write:?}, read bag {t_bag:?} ({} B), read mcap {t_mcap:?} ({} B)",
        recs.len(),
        size(&bag),
        size(&mc)
    );
}
