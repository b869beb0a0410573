//! A ROS 2 bag directory written by another program: the TI recording converted by the
//! `rosbags` Python package (`rosbags-convert --dst-storage mcap`) reads as the same IMU, radar
//! and barometer records as the ROS 1 bag it came from. Skipped, with a message, where
//! rosbags-convert or the recording is not available.

use sensors::io::{open_recording, RosReadOptions};
use sensors::Record;
use std::path::PathBuf;
use std::process::Command;

fn recording() -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ti-mmwave-demo/ti_mmwave_rospkg_demo.bag");
    if p.is_file() {
        Some(p)
    } else {
        eprintln!("skipped: {} not found", p.display());
        None
    }
}

/// `rosbags-convert SRC -> DST` (MCAP storage), or why it cannot run here.
fn convert(src: &std::path::Path, dst: &std::path::Path) -> Result<(), String> {
    let out = Command::new("rosbags-convert")
        .arg("--src")
        .arg(src)
        .arg("--dst")
        .arg(dst)
        .args(["--dst-storage", "mcap"])
        .output()
        .map_err(|e| format!("rosbags-convert cannot be started ({e}); `pip install rosbags` provides it"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!("rosbags-convert failed: {}", String::from_utf8_lossy(&out.stderr)))
    }
}

/// IMU, radar and barometer records (the streams both containers carry).
fn sensor_records(path: &std::path::Path) -> Vec<Record> {
    let reader = open_recording(path, &RosReadOptions::default()).unwrap();
    reader.map(|r| r.unwrap()).filter(|r| matches!(r, Record::Imu(_) | Record::Radar(_) | Record::Baro(_))).collect()
}

#[test]
fn rosbags_converted_ti_recording_reads_as_the_ros1_bag() {
    let Some(bag) = recording() else { return };
    let scratch = std::env::temp_dir().join(format!("rio-rosbags-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&scratch);
    std::fs::create_dir_all(&scratch).unwrap();
    let dst = scratch.join("ti_ros2");
    if let Err(why) = convert(&bag, &dst) {
        let _ = std::fs::remove_dir_all(&scratch);
        // The converter is not our code: missing, or a version with another command line, is a skip.
        eprintln!("skipped: {why}");
        return;
    }
    assert!(dst.join("metadata.yaml").is_file(), "rosbags wrote no metadata.yaml");
    let (ros1, ros2) = (sensor_records(&bag), sensor_records(&dst));
    let _ = std::fs::remove_dir_all(&scratch);
    let count = |v: &[Record], f: fn(&Record) -> bool| v.iter().filter(|r| f(r)).count();
    let baro = count(&ros1, |r| matches!(r, Record::Baro(_)));
    assert!(baro > 1900, "{baro} barometer samples");
    assert_eq!(count(&ros1, |r| matches!(r, Record::Radar(_))), 412);
    assert_eq!(ros1.len(), ros2.len());
    for (i, (a, b)) in ros1.iter().zip(&ros2).enumerate() {
        assert_eq!(a, b, "record {i}");
    }
    eprintln!("{} records identical ({baro} barometer)", ros1.len());
}
