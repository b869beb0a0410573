//! Our MCAP and bag files against an independent implementation, the Python `rosbags` package
//! (`rosbags-convert`): an MCAP file of our writer, in a ROS 2 bag directory, converted to
//! ROS 1 bags (uncompressed, lz4 and bz2 chunks) that our bag reader reads as the records we
//! wrote; and a bag of ours converted to an MCAP file with zstd chunks that our MCAP reader
//! reads the same. Skipped, with a message, where rosbags-convert is not installed.

use crate::common::*;
use sensors::io::ros::convert::RosEncoder;
use sensors::io::ros::wire::Dialect;
use sensors::io::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// Runs `rosbags-convert ARGS`; `None` (and a message) when it is not installed.
fn rosbags_convert(args: &[&std::ffi::OsStr]) -> Option<()> {
    match Command::new("rosbags-convert").args(args).output() {
        Err(e) => {
            eprintln!("skipped: rosbags-convert cannot be started ({e}); `pip install rosbags` provides it");
            None
        }
        Ok(out) => {
            let err = String::from_utf8_lossy(&out.stderr);
            assert!(out.status.success(), "rosbags-convert {args:?} failed: {err}");
            Some(())
        }
    }
}

/// metadata.yaml of a bag directory holding `file`, with the messages of each topic, as
/// `ros2 bag record` writes it (rosbags reads the topic list and counts from it).
fn metadata(file: &str, topics: &BTreeMap<String, (&str, u64)>, start: i64, duration: i64) -> String {
    let total: u64 = topics.values().map(|t| t.1).sum();
    let mut y = format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  \
         relative_file_paths:\n    - {file}\n  duration:\n    nanoseconds: {duration}\n  \
         starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {total}\n  \
         compression_format: \"\"\n  compression_mode: \"\"\n  topics_with_message_count:\n"
    );
    for (topic, (ty, n)) in topics {
        y += &format!(
            "    - topic_metadata:\n        name: {topic}\n        type: {ty}\n        \
             serialization_format: cdr\n        offered_qos_profiles: \"\"\n      message_count: {n}\n"
        );
    }
    y + &format!("  files:\n    - path: {file}\n      message_count: {total}\n")
}

/// A ROS 2 bag directory `dir` with one MCAP file of `recs` written by our writer.
fn write_ros2_bag(dir: &Path, recs: &[sensors::Record]) {
    std::fs::create_dir_all(dir).unwrap();
    let o = RosWriteOptions::default();
    let mut w = McapWriter::create(dir.join("run_0.mcap"), &o).unwrap();
    let mut enc = RosEncoder::new(&o, Dialect::Cdr { big_endian: false });
    let mut topics = BTreeMap::new();
    for m in recs.iter().flat_map(|r| enc.encode(r)) {
        topics.entry(m.topic.clone()).or_insert((m.kind.ros2_name(), 0)).1 += 1;
        w.write_message(&m.topic, m.kind, m.time, &m.data).unwrap();
    }
    w.finish().unwrap();
    let (start, end) = (recs[0].time().0, recs.last().unwrap().time().0);
    std::fs::write(dir.join("metadata.yaml"), metadata("run_0.mcap", &topics, start, end - start)).unwrap();
}

#[test]
fn our_mcap_converted_by_rosbags_reads_back_from_ros1_bags() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let src = d.path().join("ros2");
    write_ros2_bag(&src, &recs);
    assert_same(&collect(open_recording(&src, &RosReadOptions::default()).unwrap()), &recs);
    for compress in ["none", "lz4", "bz2"] {
        let dst = d.path().join(format!("{compress}.bag"));
        let args = ["--src".as_ref(), src.as_os_str(), "--dst".as_ref(), dst.as_os_str(), "--compress".as_ref()];
        let Some(()) = rosbags_convert(&[&args[..], &[compress.as_ref()]].concat()) else { return };
        let field = format!("compression={compress}");
        assert!(std::fs::read(&dst).unwrap().windows(field.len()).any(|w| w == field.as_bytes()), "{field}");
        let mut r = Ros1BagReader::open(&dst, &RosReadOptions::default()).unwrap();
        assert_same(&collect(&mut r), &recs);
        assert!(r.report().warnings.is_empty(), "{compress}: {:?}", r.report().warnings);
    }
}

#[test]
fn zstd_mcap_written_by_rosbags_reads_as_our_bag() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let bag = d.path().join("a.bag");
    let mut w = Ros1BagWriter::create(&bag, &RosWriteOptions::default()).unwrap();
    recs.iter().for_each(|r| w.write(r).unwrap());
    w.finish().unwrap();
    let dst = d.path().join("zstd");
    let args = [
        "--src".as_ref(),
        bag.as_os_str(),
        "--dst".as_ref(),
        dst.as_os_str(),
        "--dst-storage".as_ref(),
        "mcap".as_ref(),
        "--compress".as_ref(),
        "zstd".as_ref(),
        "--compress-mode".as_ref(),
        "storage".as_ref(),
    ];
    let Some(()) = rosbags_convert(&args) else { return };
    let file = std::fs::read_dir(&dst)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|x| x == "mcap"));
    let bytes = std::fs::read(file.unwrap()).unwrap();
    assert!(bytes.windows(8).any(|w| w == b"\x04\0\0\0zstd"), "rosbags wrote no zstd chunk");
    assert_same(&collect(open_recording(&dst, &RosReadOptions::default()).unwrap()), &recs);
}
