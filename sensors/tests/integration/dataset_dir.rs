//! The dataset directory: round trip, a third-party recording, and bad input.

use crate::common::*;
use sensors::io::*;
use sensors::{Record, Time};
use std::fs;
use std::path::{Path, PathBuf};

fn write_dir(dir: &Path, records: &[Record]) {
    let mut w = DatasetWriter::create(dir, &DatasetWriteOptions { intensity: true }).unwrap();
    for r in records {
        w.write(r).unwrap();
    }
    w.write_extrinsics(&sensors::Extrinsics::identity()).unwrap();
    w.finish().unwrap();
}

fn open(dir: &Path) -> DatasetReader {
    DatasetReader::open(dir, &DatasetReadOptions::default()).unwrap()
}

/// A directory with the given file contents.
fn dir_with(imu: &str, radar: &str) -> tempfile::TempDir {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("imu.csv"), imu).unwrap();
    fs::write(d.path().join("radar.csv"), radar).unwrap();
    d
}

#[test]
fn round_trip_is_identical() {
    let recs = sample_records();
    let d = tempfile::tempdir().unwrap();
    write_dir(d.path(), &recs);
    let mut rd = open(d.path());
    let back = collect(&mut rd);
    assert_same(&back, &recs);
    assert_eq!(rd.extrinsics(), Some(sensors::Extrinsics::identity()));
    let rep = rd.report();
    assert_eq!((rep.imu_samples, rep.radar_scans, rep.radar_points, rep.ground_truth_poses), (200, 10, 50, 50));
    assert_eq!(rep.baro_samples, 50);
    assert!(rep.warnings.is_empty(), "{:?}", rep.warnings);
}

#[test]
fn columns_by_name_unknown_ignored_intensity_optional() {
    let d = dir_with(
        "wz,wy,wx,t,extra,az,ay,ax\n0.3,0.2,0.1,1.5,zzz,9.8,0,0\n",
        "snr,doppler,t,z,y,x\n5,-1.0,1.5,0,0,2\n7,0.5,1.5,0,1,2\n",
    );
    let r = collect(open(d.path()));
    assert_eq!(r.len(), 2);
    let Record::Imu(s) = &r[0] else { panic!() };
    assert_eq!(s.t, Time(1_500_000_000));
    assert_eq!((s.gyro.x, s.gyro.z, s.accel.z), (0.1, 0.3, 9.8));
    let Record::Radar(scan) = &r[1] else { panic!() };
    assert_eq!(scan.points.len(), 2);
    assert_eq!(scan.points[1].intensity, None);
    assert_eq!(scan.points[1].position.y, 1.0);
}

fn flight(name: &str) -> Option<PathBuf> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data").join(name);
    if p.is_dir() {
        Some(p)
    } else {
        println!("note: {} is missing; skipping the third-party check", p.display());
        None
    }
}

#[test]
fn reads_third_party_flight_a() {
    let Some(dir) = flight("flight-a") else { return };
    let mut rd = open(&dir);
    let (mut scans, mut points, mut imu, mut gt) = (0u64, 0u64, 0u64, 0u64);
    let (mut first_imu, mut last_imu, mut first_scan, mut last_scan) = (None, None, None, None);
    let mut prev = Time(i64::MIN);
    for r in &mut rd {
        let r = r.unwrap();
        assert!(r.time() >= prev, "time order");
        prev = r.time();
        match &r {
            Record::Imu(s) => {
                imu += 1;
                first_imu.get_or_insert(s.t);
                last_imu = Some(s.t);
            }
            Record::Radar(s) => {
                scans += 1;
                points += s.points.len() as u64;
                first_scan.get_or_insert(s.t);
                last_scan = Some(s.t);
            }
            Record::GroundTruth(_) => gt += 1,
            Record::Baro(_) => panic!("flight-a has no baro.csv"),
        }
    }
    // Counted independently from the files: lines minus headers; distinct radar t values.
    let lines = |f: &str| fs::read_to_string(dir.join(f)).unwrap().lines().count() as u64;
    let radar_text = fs::read_to_string(dir.join("radar.csv")).unwrap();
    let mut ts: Vec<&str> = radar_text.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    ts.dedup();
    assert_eq!(imu, lines("imu.csv") - 1);
    assert_eq!(points, lines("radar.csv") - 1);
    assert_eq!(scans, ts.len() as u64);
    assert_eq!(gt, lines("groundtruth.tum") - 1);
    assert_eq!(first_imu, Some(Time(1_700_000_000_000_000_000)));
    assert_eq!(first_scan, Some(Time::parse_seconds("1700000000.011000").unwrap()));
    assert_eq!(last_scan, Time::parse_seconds(ts.last().unwrap()));
    assert!(last_imu.unwrap().seconds_since(first_imu.unwrap()) > 59.0);
    let e = rd.extrinsics().expect("calibration.toml");
    assert_eq!(e.translation, nalgebra::Vector3::new(0.075, -0.01, -0.04));
    let q = e.rotation.as_ref();
    assert!((q.j - 0.38268343236509).abs() < 1e-12 && (q.w - 0.923879532511287).abs() < 1e-12);
    // Realistic data: no unit warnings, nothing reordered.
    let rep = rd.report();
    assert_eq!(rep.reordered, 0);
    assert!(!rep.warnings.iter().any(|w| matches!(w, Warning::AccelLooksLikeG { .. })));
    println!("flight-a: {imu} IMU, {scans} scans, {points} points, {gt} poses");
}

#[test]
fn missing_column_names_file_line_and_column() {
    let d = dir_with("t,ax,ay,az,wx,wy\n", "t,x,y,z,doppler\n");
    let e = DatasetReader::open(d.path(), &DatasetReadOptions::default()).err().unwrap();
    assert!(e.path.ends_with("imu.csv"));
    assert_eq!(e.location, Location::Line(1));
    assert!(matches!(&*e.kind, ReadErrorKind::MissingColumn(c) if c == "wz"), "{e}");
    assert!(e.to_string().contains("imu.csv: line 1: missing column `wz`"), "{e}");
}

#[test]
fn missing_file_is_an_error() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("imu.csv"), "t,ax,ay,az,wx,wy,wz\n").unwrap();
    let e = DatasetReader::open(d.path(), &DatasetReadOptions::default()).err().unwrap();
    assert!(e.path.ends_with("radar.csv"), "{e}");
}

#[test]
fn nan_inf_and_garbage_are_errors_with_line() {
    for (bad, col) in [("nan", "ay"), ("inf", "ay"), ("-inf", "ay"), ("1.2.3", "ay")] {
        let d = dir_with(&format!("t,ax,ay,az,wx,wy,wz\n1,0,0,9.8,0,0,0\n2,0,{bad},9.8,0,0,0\n"), "t,x,y,z,doppler\n");
        let e = first_error(open(d.path()));
        assert_eq!(e.location, Location::Line(3), "{e}");
        assert!(e.to_string().contains(col), "{e}");
    }
    let d = dir_with("t,ax,ay,az,wx,wy,wz\nNaN,0,0,9.8,0,0,0\n", "t,x,y,z,doppler\n");
    assert!(first_error(open(d.path())).to_string().contains("`t`"));
    let d = dir_with("t,ax,ay,az,wx,wy,wz\n", "t,x,y,z,doppler,intensity\n1,1,1,1,0,nan\n");
    let e = first_error(open(d.path()));
    assert!(e.path.ends_with("radar.csv") && e.to_string().contains("intensity"), "{e}");
}

#[test]
fn truncated_row_is_an_error() {
    let d = dir_with("t,ax,ay,az,wx,wy,wz\n1,0,0,9.8,0,0,0\n2,0,0,9.8", "t,x,y,z,doppler\n");
    let e = first_error(open(d.path()));
    assert_eq!(e.location, Location::Line(3));
    assert!(matches!(*e.kind, ReadErrorKind::RowLength { expected: 7, found: 4 }), "{e}");
}

fn imu_rows(times: &[&str]) -> String {
    let mut s = String::from("t,ax,ay,az,wx,wy,wz\n");
    for t in times {
        s.push_str(&format!("{t},0,0,9.81,0,0,0\n"));
    }
    s
}

#[test]
fn reorders_within_window_and_drops_duplicates() {
    let d = dir_with(&imu_rows(&["1.00", "1.02", "1.01", "1.03", "1.03", "1.04"]), "t,x,y,z,doppler\n");
    let mut rd = open(d.path());
    let times: Vec<i64> = collect(&mut rd).iter().map(|r| r.time().0 / 10_000_000).collect();
    assert_eq!(times, vec![100, 101, 102, 103, 104]);
    let rep = rd.report();
    assert_eq!((rep.reordered, rep.duplicates_dropped), (1, 1));
    assert!(rep.warnings.iter().any(|w| matches!(w, Warning::DuplicateDropped { stream: "IMU", .. })));
}

#[test]
fn rejects_beyond_window() {
    let d = dir_with(&imu_rows(&["1.0", "1.1", "1.2", "1.3", "1.05"]), "t,x,y,z,doppler\n");
    let e = first_error(open(d.path()));
    assert!(e.path.ends_with("imu.csv"));
    assert_eq!(e.location, Location::Line(6));
    assert!(matches!(*e.kind, ReadErrorKind::OutOfOrder { .. }), "{e}");
}

#[test]
fn warns_about_g_and_deg_per_s() {
    let mut s = String::from("t,ax,ay,az,wx,wy,wz\n");
    for i in 0..300 {
        s.push_str(&format!("{}.{:03},0,0,1.0,60,0,0\n", 10 + i / 1000, i % 1000));
    }
    let d = dir_with(&s, "t,x,y,z,doppler\n");
    let mut rd = open(d.path());
    assert_eq!(collect(&mut rd).len(), 300);
    let w = &rd.report().warnings;
    assert!(w.iter().any(|w| matches!(w, Warning::AccelLooksLikeG { .. })), "{w:?}");
    assert!(w.iter().any(|w| matches!(w, Warning::GyroLooksLikeDegrees { .. })), "{w:?}");
}

#[test]
fn bad_calibration_and_tum_are_errors() {
    let d = dir_with("t,ax,ay,az,wx,wy,wz\n", "t,x,y,z,doppler\n");
    fs::write(d.path().join("calibration.toml"), "[radar_in_imu]\ntranslation = [0, 0]\n").unwrap();
    let e = DatasetReader::open(d.path(), &DatasetReadOptions::default()).err().unwrap();
    assert!(e.path.ends_with("calibration.toml"), "{e}");
    fs::remove_file(d.path().join("calibration.toml")).unwrap();
    fs::write(d.path().join("groundtruth.tum"), "# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0\n").unwrap();
    let e = first_error(open(d.path()));
    assert!(e.path.ends_with("groundtruth.tum"));
    assert_eq!(e.location, Location::Line(3));
}

/// A directory with a baro.csv and no IMU or radar rows.
fn dir_with_baro(baro: &str) -> tempfile::TempDir {
    let d = dir_with("t,ax,ay,az,wx,wy,wz\n", "t,x,y,z,doppler\n");
    fs::write(d.path().join("baro.csv"), baro).unwrap();
    d
}

#[test]
fn baro_csv_is_merged_in_time_order() {
    let d =
        dir_with("t,ax,ay,az,wx,wy,wz\n1.00,0,0,9.8,0,0,0\n1.04,0,0,9.8,0,0,0\n", "t,x,y,z,doppler\n1.03,1,0,0,0\n");
    fs::write(d.path().join("baro.csv"), "t,pressure\n1.01,101325.5\n1.03,101325.25\n1.05,101324\n").unwrap();
    let mut rd = open(d.path());
    let r = collect(&mut rd);
    let kinds: Vec<&str> = r
        .iter()
        .map(|r| match r {
            Record::Imu(_) => "imu",
            Record::Radar(_) => "radar",
            Record::Baro(_) => "baro",
            Record::GroundTruth(_) => "gt",
        })
        .collect();
    // At equal times radar comes before the barometer.
    assert_eq!(kinds, ["imu", "baro", "radar", "baro", "imu", "baro"]);
    let Record::Baro(b) = &r[1] else { panic!() };
    assert_eq!((b.t, b.pressure_pa), (Time(1_010_000_000), 101325.5));
    assert_eq!(rd.report().baro_samples, 3);
}

#[test]
fn baro_csv_is_optional() {
    let d = dir_with("t,ax,ay,az,wx,wy,wz\n1,0,0,9.8,0,0,0\n", "t,x,y,z,doppler\n");
    assert_eq!(collect(open(d.path())).len(), 1);
}

#[test]
fn bad_baro_rows_name_file_line_and_column() {
    let cases = [
        ("t,pressure\n1.0,101325\n1.1,nan\n", 3, "column `pressure`: value nan is not finite"),
        ("t,pressure\n1.0,101325\n1.1,inf\n", 3, "pressure"),
        ("t,pressure\n1.0,0\n", 2, "column `pressure`: value 0 is not positive"),
        ("t,pressure\n1.0,-5.5\n", 2, "not positive"),
        ("t,pressure\n1.0,101325\n1.1,hPa\n", 3, "cannot parse `hPa`"),
        ("t,pressure\n1.0,101325\n1.1,101325\n1.05,101325\n", 4, "column `t`: time 1.050000000 is before"),
        ("t,pressure\n1.0,101325\n1.1\n", 3, "row has 1 fields"),
    ];
    for (text, line, what) in cases {
        let e = first_error(open(dir_with_baro(text).path()));
        assert!(e.path.ends_with("baro.csv"), "{e}");
        assert_eq!(e.location, Location::Line(line), "{text}: {e}");
        assert!(e.to_string().contains(what), "{text}: {e}");
    }
    let e = DatasetReader::open(dir_with_baro("t,p\n").path(), &DatasetReadOptions::default()).err().unwrap();
    assert!(e.to_string().contains("baro.csv: line 1: missing column `pressure`"), "{e}");
}

#[test]
fn reads_the_barometer_of_flight_b() {
    let Some(dir) = flight("flight-b") else { return };
    let mut rd = open(&dir);
    let baro: Vec<sensors::BaroSample> =
        (&mut rd).map(|r| r.unwrap()).filter_map(|r| if let Record::Baro(b) = r { Some(b) } else { None }).collect();
    let lines = fs::read_to_string(dir.join("baro.csv")).unwrap().lines().count();
    assert_eq!(baro.len(), lines - 1);
    assert_eq!(baro[0].t, Time(1_700_000_000_000_000_000));
    assert_eq!(baro[0].pressure_pa, 101323.349);
    assert!(baro.iter().all(|b| (90_000.0..110_000.0).contains(&b.pressure_pa)));
}

#[test]
fn baro_round_trip_through_the_writer() {
    let d = tempfile::tempdir().unwrap();
    let recs = sample_records();
    write_dir(d.path(), &recs);
    let text = fs::read_to_string(d.path().join("baro.csv")).unwrap();
    assert!(text.starts_with("t,pressure\n1700000000.002000000,"), "{}", &text[..60]);
    // A directory written without barometer records has no baro.csv.
    let e = tempfile::tempdir().unwrap();
    let no_baro: Vec<Record> = recs.into_iter().filter(|r| !matches!(r, Record::Baro(_))).collect();
    write_dir(e.path(), &no_baro);
    assert!(!e.path().join("baro.csv").exists());
    assert_same(&collect(open(e.path())), &no_baro);
}
