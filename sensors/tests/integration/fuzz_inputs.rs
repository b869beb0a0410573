//! Property tests: arbitrary bytes and arbitrary rows give errors or records, never panics.

use proptest::prelude::*;
use sensors::io::*;
use std::fs;

fn cfg() -> ProptestConfig {
    ProptestConfig { cases: 64, ..ProptestConfig::default() }
}

/// Drains a reader; returns whether it ended in an error.
fn drain<I: Iterator<Item = Result<sensors::Record, ReadError>>>(it: I) -> bool {
    let mut err = false;
    for (i, r) in it.enumerate() {
        if r.is_err() {
            err = true;
        }
        assert!(i < 1_000_000);
    }
    err
}

/// A valid small bag / MCAP file, to mutate.
fn valid(ext: &str) -> Vec<u8> {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join(format!("v.{ext}"));
    let recs: Vec<sensors::Record> = (0..20)
        .map(|i| {
            sensors::Record::Imu(sensors::ImuSample {
                t: sensors::Time(1_000_000_000 + i * 5_000_000),
                accel: nalgebra::Vector3::new(0.0, 0.0, 9.81),
                gyro: nalgebra::Vector3::zeros(),
            })
        })
        .chain(std::iter::once(sensors::Record::Radar(sensors::RadarScan {
            t: sensors::Time(1_050_000_000),
            points: vec![],
        })))
        .collect();
    let o = RosWriteOptions::default();
    if ext == "bag" {
        let mut w = Ros1BagWriter::create(&p, &o).unwrap();
        recs.iter().for_each(|r| w.write(r).unwrap());
        w.finish().unwrap();
    } else {
        let mut w = McapWriter::create(&p, &o).unwrap();
        recs.iter().for_each(|r| w.write(r).unwrap());
        w.finish().unwrap();
    }
    fs::read(p).unwrap()
}

proptest! {
    #![proptest_config(cfg())]

    #[test]
    fn arbitrary_bytes_to_every_reader(bytes in proptest::collection::vec(any::<u8>(), 0..2000)) {
        let d = tempfile::tempdir().unwrap();
        for name in ["x.bag", "x.mcap"] {
            let p = d.path().join(name);
            fs::write(&p, &bytes).unwrap();
            if let Ok(r) = open_recording(&p, &RosReadOptions::default()) { drain(r); }
        }
        let p = d.path().join("x.tum");
        fs::write(&p, &bytes).unwrap();
        let _ = read_tum(&p);
        let _ = read_states_csv(&p);
        let _ = read_calibration(&p);
        let dir = d.path().join("ds");
        fs::create_dir(&dir).unwrap();
        fs::write(dir.join("imu.csv"), &bytes).unwrap();
        fs::write(dir.join("radar.csv"), &bytes).unwrap();
        if let Ok(r) = DatasetReader::open(&dir, &DatasetReadOptions::default()) { drain(r); }
    }

    #[test]
    fn mutated_containers(pos in any::<prop::sample::Index>(), val in any::<u8>(), cut in any::<prop::sample::Index>(), mcap in any::<bool>()) {
        let ext = if mcap { "mcap" } else { "bag" };
        let mut b = valid(ext);
        let i = pos.index(b.len());
        b[i] = val;
        let c = cut.index(b.len() + 1);
        let d = tempfile::tempdir().unwrap();
        for (k, data) in [&b[..], &b[..c]].iter().enumerate() {
            let p = d.path().join(format!("m{k}.{ext}"));
            fs::write(&p, data).unwrap();
            if let Ok(r) = open_recording(&p, &RosReadOptions::default()) { drain(r); }
        }
    }

    #[test]
    fn arbitrary_rows(rows in proptest::collection::vec(
        (prop_oneof![Just("1.5".to_string()), Just("nan".to_string()), Just("".to_string()), "[-0-9.e]{0,12}", any::<f64>().prop_map(|v| v.to_string())],
         proptest::collection::vec(any::<f64>().prop_map(|v| v.to_string()), 0..8)), 0..30)) {
        let d = tempfile::tempdir().unwrap();
        let mut imu = String::from("t,ax,ay,az,wx,wy,wz\n");
        let mut radar = String::from("t,x,y,z,doppler,intensity\n");
        for (t, vals) in &rows {
            imu.push_str(&format!("{t},{}\n", vals.join(",")));
            radar.push_str(&format!("{t},{}\n", vals.join(",")));
        }
        fs::write(d.path().join("imu.csv"), imu).unwrap();
        fs::write(d.path().join("radar.csv"), radar).unwrap();
        let r = DatasetReader::open(d.path(), &DatasetReadOptions::default()).unwrap();
        drain(r);
    }
}
