//! ROS 2 bag directories: metadata.yaml and MCAP files (split in time) read as one stream.

use crate::common::*;
use sensors::io::*;
use sensors::{Extrinsics, Record, Time};
use std::fs;
use std::path::Path;

fn write_mcap(path: &Path, recs: &[Record]) {
    let mut w = McapWriter::create(path, &RosWriteOptions::default()).unwrap();
    recs.iter().for_each(|r| w.write(r).unwrap());
    w.finish().unwrap();
}

fn metadata(storage: &str, files: &[&str]) -> String {
    let list: String = files.iter().map(|f| format!("    - {f}\n")).collect();
    format!(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: {storage}\n  compression_format: \"\"\n  \
         compression_mode: \"\"\n  relative_file_paths:\n{list}  files:\n    - path: {}\n",
        files[0]
    )
}

/// A bag directory of `recs` in two MCAP files split at the middle of the recording.
fn split_bag(dir: &Path, recs: &[Record]) {
    fs::create_dir_all(dir).unwrap();
    let split = Time(T0 + 500_000_000);
    let (a, b): (Vec<Record>, Vec<Record>) = recs.iter().cloned().partition(|r| r.time() < split);
    write_mcap(&dir.join("run_0.mcap"), &a);
    write_mcap(&dir.join("run_1.mcap"), &b);
    fs::write(dir.join("metadata.yaml"), metadata("mcap", &["run_0.mcap", "run_1.mcap"])).unwrap();
}

#[test]
fn two_files_read_as_one_stream() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let bag = d.path().join("run");
    split_bag(&bag, &recs);
    let mut r = open_recording(&bag, &RosReadOptions::default()).unwrap();
    assert_same(&collect(&mut r), &recs);
    assert_eq!(r.report().baro_samples, 50);
    assert!(r.report().warnings.is_empty(), "{:?}", r.report().warnings);
    assert_eq!(r.extrinsics(), None);
}

#[test]
fn files_in_the_order_of_metadata_yaml() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    split_bag(d.path(), &recs);
    // Listed the wrong way round: the later file first, so the earlier one is out of order.
    fs::write(d.path().join("metadata.yaml"), metadata("mcap", &["run_1.mcap", "run_0.mcap"])).unwrap();
    let e = first_error(open_recording(d.path(), &RosReadOptions::default()).unwrap());
    assert!(matches!(*e.kind, ReadErrorKind::OutOfOrder { .. }), "{e}");
    assert!(e.path.ends_with("run_0.mcap"), "{e}");
}

#[test]
fn calibration_inside_or_beside_the_directory() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    let bag = d.path().join("run");
    split_bag(&bag, &recs);
    let beside = Extrinsics { translation: nalgebra::Vector3::new(0.1, 0.0, 0.0), ..Extrinsics::identity() };
    write_calibration(d.path().join("calibration.toml"), &beside).unwrap();
    assert_eq!(open_recording(&bag, &RosReadOptions::default()).unwrap().extrinsics(), Some(beside));
    write_calibration(bag.join("calibration.toml"), &Extrinsics::identity()).unwrap();
    assert_eq!(open_recording(&bag, &RosReadOptions::default()).unwrap().extrinsics(), Some(Extrinsics::identity()));
}

#[test]
fn other_storage_and_broken_metadata_are_clear_errors() {
    let d = tempfile::tempdir().unwrap();
    split_bag(d.path(), &sample_records());
    let open = || open_recording(d.path(), &RosReadOptions::default()).err().unwrap();
    fs::write(d.path().join("metadata.yaml"), metadata("sqlite3", &["run_0.db3"])).unwrap();
    let e = open();
    assert!(e.path.ends_with("metadata.yaml"), "{e}");
    assert!(e.to_string().contains("convert with `ros2 bag convert` to mcap"), "{e}");
    fs::write(d.path().join("metadata.yaml"), metadata("mcap", &["run_0.mcap", "run_2.mcap"])).unwrap();
    assert!(open().to_string().contains("run_2.mcap, which does not exist"));
    let compressed = metadata("mcap", &["run_0.mcap"]).replace("compression_format: \"\"", "compression_format: zstd");
    fs::write(d.path().join("metadata.yaml"), compressed).unwrap();
    assert!(open().to_string().contains("zstd-compressed"));
    fs::write(d.path().join("metadata.yaml"), "hello: world\n").unwrap();
    assert!(open().to_string().contains("not a ROS 2 bag"));
}
