//! The real TI recording (shared/data/ti-mmwave-demo, see its README): what the reader makes
//! of it. Skipped where the file is not beside the repository.

use sensors::io::*;
use sensors::{BaroSample, Record};
use std::path::PathBuf;

fn recording() -> Option<PathBuf> {
    let p =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/ti-mmwave-demo/ti_mmwave_rospkg_demo.bag");
    if p.is_file() {
        Some(p)
    } else {
        println!("skipped: {} not found", p.display());
        None
    }
}

#[test]
fn barometer_of_the_ti_recording() {
    let Some(bag) = recording() else { return };
    let mut r = Ros1BagReader::open(&bag, &RosReadOptions::default()).unwrap();
    assert_eq!(r.baro_topic(), Some("/sensor_platform/baro"));
    let recs: Vec<Record> = (&mut r).map(|r| r.unwrap()).collect();
    let baro: Vec<BaroSample> =
        recs.iter().filter_map(|r| if let Record::Baro(b) = r { Some(*b) } else { None }).collect();
    assert!((1900..2200).contains(&baro.len()), "{} baro samples", baro.len());
    let (lo, hi) = baro.iter().fold((f64::MAX, f64::MIN), |(lo, hi), b| (lo.min(b.pressure_pa), hi.max(b.pressure_pa)));
    // Indoors, hand-carried within about a metre of height: near 1 atm, and the extremes of
    // single samples (noise included) within some 10 m of height.
    assert!(lo > 90_000.0 && hi < 110_000.0, "{lo}..{hi} Pa");
    assert!(hi - lo < 120.0, "{lo}..{hi} Pa");
    // On the IMU clock: the barometer spans the IMU's time.
    let imu: Vec<_> = recs.iter().filter(|r| matches!(r, Record::Imu(_))).map(|r| r.time()).collect();
    let (b0, b1) = (baro[0].t, baro.last().unwrap().t);
    assert!(b0.seconds_since(imu[0]).abs() < 1.0 && b1.seconds_since(*imu.last().unwrap()).abs() < 1.0);
    let rate = (baro.len() - 1) as f64 / b1.seconds_since(b0);
    assert!((45.0..56.0).contains(&rate), "{rate} Hz");
    println!("{} baro samples, {lo:.1}..{hi:.1} Pa, {rate:.1} Hz", baro.len());
}

#[test]
fn the_ti_recording_is_timed_by_the_previous_trigger() {
    let Some(bag) = recording() else { return };
    let mut r = Ros1BagReader::open(&bag, &RosReadOptions::default()).unwrap();
    let scans = (&mut r).filter_map(|r| if let Ok(Record::Radar(s)) = r { Some(s.t) } else { None }).count();
    let rep = r.report();
    assert!(rep.warnings.iter().any(|w| matches!(w, Warning::TriggerFrameChosen { frame, .. } if frame == "Previous")));
    // 412 clouds; the recording begins with two triggers, so every cloud has its frame's.
    assert_eq!((scans, rep.scans_without_trigger), (412, 0));
    let latest = RosReadOptions { trigger_frame: TriggerFrame::Latest, ..Default::default() };
    let scans = Ros1BagReader::open(&bag, &latest).unwrap().filter(|r| matches!(r, Ok(Record::Radar(_)))).count();
    assert_eq!(scans, 412);
}

#[test]
fn baro_topic_option() {
    let Some(bag) = recording() else { return };
    let none = RosReadOptions { baro_topic: Some("/baro".into()), ..Default::default() };
    let e = Ros1BagReader::open(&bag, &none).err().unwrap();
    assert!(e.to_string().contains("topic `/baro` is not in the file"), "{e}");
    let wrong = RosReadOptions { baro_topic: Some("/sensor_platform/imu".into()), ..Default::default() };
    let e = Ros1BagReader::open(&bag, &wrong).err().unwrap();
    assert!(matches!(*e.kind, ReadErrorKind::WrongType { .. }), "{e}");
}
