//! A simulation written as a dataset directory (and as a bag and MCAP file) reads
//! back into the same stream.

use rio_sim::{simulate, Scenario, SimConfig, SimError};
use sensors::io::{DatasetReadOptions, DatasetReader, McapReader, Ros1BagReader, RosReadOptions, RosWriteOptions};
use sensors::Record;
use std::path::PathBuf;

/// A fresh directory under the system temp dir (removed when dropped).
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("rio-sim-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn short() -> SimConfig {
    let mut cfg = SimConfig { start_time_s: 1_700_000_000.0, ..SimConfig::scenario(Scenario::Random, 12) };
    cfg.random_flight.flight_s = 8.0;
    cfg
}

#[test]
fn dataset_reads_back_into_the_same_stream() {
    let sim = simulate(&short()).unwrap();
    let dir = TempDir::new("dataset");
    sim.write_dataset(&dir.0).unwrap();
    let reader = DatasetReader::open(&dir.0, &DatasetReadOptions::default()).unwrap();
    let extrinsics = reader.extrinsics().expect("calibration.toml written");
    let back: Vec<Record> = reader.map(|r| r.unwrap()).collect();
    assert_eq!(back, sim.records());
    assert!((extrinsics.translation - sim.extrinsics.translation).norm() < 1e-12);
    assert!(extrinsics.rotation.angle_to(&sim.extrinsics.rotation) < 1e-9);
    // The config written beside it reproduces the data.
    let cfg = SimConfig::from_toml_file(dir.0.join("sim_config.toml")).unwrap();
    assert_eq!(simulate(&cfg).unwrap().records(), sim.records());
    let truth = std::fs::read_to_string(dir.0.join("radar_truth.csv")).unwrap();
    assert_eq!(truth.lines().count() - 1, sim.stats.points);
}

#[test]
fn bag_and_mcap_hold_the_same_counts() {
    let sim = simulate(&short()).unwrap();
    let dir = TempDir::new("containers");
    let count = |recs: &[Record]| {
        let imu = recs.iter().filter(|r| matches!(r, Record::Imu(_))).count();
        let radar = recs.iter().filter(|r| matches!(r, Record::Radar(_))).count();
        (imu, radar)
    };
    let expect = count(&sim.records());
    let (bag, mcap) = (dir.0.join("sim.bag"), dir.0.join("sim.mcap"));
    sim.write_bag(&bag, &RosWriteOptions::default()).unwrap();
    sim.write_mcap(&mcap, &RosWriteOptions::default()).unwrap();
    let from_bag: Vec<Record> =
        Ros1BagReader::open(&bag, &RosReadOptions::default()).unwrap().map(|r| r.unwrap()).collect();
    let from_mcap: Vec<Record> =
        McapReader::open(&mcap, &RosReadOptions::default()).unwrap().map(|r| r.unwrap()).collect();
    assert_eq!(count(&from_bag), expect);
    assert_eq!(count(&from_mcap), expect);
}

#[test]
fn writing_into_an_impossible_place_is_an_error() {
    let sim = simulate(&short()).unwrap();
    let dir = TempDir::new("blocked");
    let file = dir.0.join("a-file");
    std::fs::write(&file, "x").unwrap();
    assert!(matches!(sim.write_dataset(file.join("sub")), Err(SimError::Write(_))));
}

#[test]
fn the_barometer_is_written_and_leaves_imu_and_radar_as_they_were() {
    let sim = simulate(&short()).unwrap();
    let expected = (sim.stats.duration_s * 50.0).floor() + 1.0;
    assert_eq!(sim.baro.len() as f64, expected, "baro samples at 50 Hz");
    // Its own random stream: without it, IMU, radar and ground truth are bit-identical.
    let mut off = short();
    off.baro.enabled = false;
    let without = simulate(&off).unwrap();
    assert!(without.baro.is_empty());
    let not_baro = |r: &Record| !matches!(r, Record::Baro(_));
    let rest: Vec<Record> = sim.records().into_iter().filter(not_baro).collect();
    assert_eq!(rest, without.records());
    // baro.csv and FluidPressure in both containers read back exactly.
    let dir = TempDir::new("baro");
    sim.write_dataset(&dir.0).unwrap();
    assert!(dir.0.join("baro.csv").is_file());
    let baro = |recs: Vec<Record>| -> Vec<sensors::BaroSample> {
        recs.into_iter().filter_map(|r| if let Record::Baro(b) = r { Some(b) } else { None }).collect()
    };
    let from_dir = DatasetReader::open(&dir.0, &DatasetReadOptions::default()).unwrap().map(|r| r.unwrap()).collect();
    assert_eq!(baro(from_dir), sim.baro);
    let (bag, mcap) = (dir.0.join("sim.bag"), dir.0.join("sim.mcap"));
    sim.write_bag(&bag, &RosWriteOptions::default()).unwrap();
    sim.write_mcap(&mcap, &RosWriteOptions::default()).unwrap();
    let from_bag = Ros1BagReader::open(&bag, &RosReadOptions::default()).unwrap().map(|r| r.unwrap()).collect();
    let from_mcap = McapReader::open(&mcap, &RosReadOptions::default()).unwrap().map(|r| r.unwrap()).collect();
    assert_eq!(baro(from_bag), sim.baro);
    assert_eq!(baro(from_mcap), sim.baro);
    // Heights near the flight's: the default offset of 3 m plus drift, noise and gusts.
    let h0 = sensors::baro::height_m(sim.baro[0].pressure_pa, sensors::baro::SEA_LEVEL_PA);
    assert!((h0 - 3.0 - sim.ground_truth[0].position.z).abs() < 1.0, "{h0}");
}
