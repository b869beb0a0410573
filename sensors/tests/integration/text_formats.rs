//! TUM, calibration.toml and the states CSV: round trips and bad input.

use nalgebra::{UnitQuaternion, Vector3};
use sensors::io::*;
use sensors::{Extrinsics, StampedPose, Time};
use std::fs;

#[test]
fn tum_round_trip_and_errors() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("t.tum");
    let poses: Vec<StampedPose> = (0..50)
        .map(|i| StampedPose {
            t: Time(1_700_000_000_123_456_789 + i * 10_000_000),
            position: Vector3::new(i as f64 * 0.1, -1e-9, 3.0),
            orientation: UnitQuaternion::from_euler_angles(0.1, -0.2, 0.03 * i as f64),
        })
        .collect();
    write_tum(&p, &poses).unwrap();
    assert_eq!(read_tum(&p).unwrap(), poses);
    fs::write(&p, "# h\n\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 0 2\n").unwrap();
    let e = read_tum(&p).unwrap_err();
    assert_eq!(e.location, Location::Line(4));
    assert!(e.to_string().contains("norm"), "{e}");
    fs::write(&p, "1 0 0 inf 0 0 0 1\n").unwrap();
    assert!(matches!(*read_tum(&p).unwrap_err().kind, ReadErrorKind::NonFinite { .. }));
}

#[test]
fn calibration_round_trip_and_errors() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("calibration.toml");
    let e = Extrinsics {
        translation: Vector3::new(0.075, -0.01, -0.04),
        rotation: UnitQuaternion::from_euler_angles(0.0, 0.785, 0.0),
    };
    write_calibration(&p, &e).unwrap();
    assert_eq!(read_calibration(&p).unwrap(), e);
    // The documented example parses.
    let doc = "[radar_in_imu]\ntranslation = [0.075, -0.01, -0.04]   # m\nrotation_xyzw = [0.0, 0.3827, 0.0, 0.9239]\n";
    let x = parse_calibration(doc, &p).unwrap();
    assert_eq!(x.translation.x, 0.075);
    for (bad, what) in [
        ("[radar_in_imu]\ntranslation = [0, 0, 0]\n", "rotation_xyzw"),
        ("[radar_in_imu]\ntranslation = [0, 0, 0]\nrotation_xyzw = [0, 0, 0, 3]\n", "norm"),
        ("[radar_in_imu]\ntranslation = [0, nan, 0]\nrotation_xyzw = [0, 0, 0, 1]\n", "not finite"),
        ("[radar_in_imu\n", "line 1"),
    ] {
        let e = parse_calibration(bad, &p).unwrap_err();
        assert!(e.to_string().contains(what), "{e}");
    }
}

#[test]
fn states_csv_round_trip_and_errors() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("states.csv");
    let names = ["px", "py", "pz", "theta_x", "bgz"];
    let rows: Vec<StateRow> = (0..10)
        .map(|i| StateRow {
            t: Time(1_700_000_000_000_000_000 + i * 5_000_000),
            position: Vector3::new(1.0, 2.0, i as f64),
            velocity: Vector3::new(0.1, 0.2, 0.3),
            orientation: UnitQuaternion::from_euler_angles(0.0, 0.0, i as f64 * 0.1),
            accel_bias: Vector3::new(0.01, 0.02, 0.03),
            gyro_bias: Vector3::new(1e-4, 2e-4, 3e-4),
            extrinsics: Some(Extrinsics::identity()),
            covariance_diagonal: vec![1e-3, 1e-3, 2e-3, 1e-6, 1e-8],
        })
        .collect();
    let mut w = StatesCsvWriter::create(&p, true, &names).unwrap();
    rows.iter().for_each(|r| w.write(r).unwrap());
    w.finish().unwrap();
    let back = read_states_csv(&p).unwrap();
    assert_eq!(back.covariance_names, names);
    assert_eq!(back.rows, rows);
    let header = fs::read_to_string(&p).unwrap().lines().next().unwrap().to_string();
    assert!(header.starts_with("t,px,py,pz,vx,vy,vz,qx,qy,qz,qw,bax,bay,baz,bgx,bgy,bgz,ext_tx"), "{header}");
    // Without extrinsics; a row of the wrong shape is refused by the writer.
    let mut w = StatesCsvWriter::create(&p, false, &[]).unwrap();
    assert!(w.write(&rows[0]).is_err());
    let r0 = StateRow { extrinsics: None, covariance_diagonal: vec![], ..rows[0].clone() };
    w.write(&r0).unwrap();
    w.finish().unwrap();
    assert_eq!(read_states_csv(&p).unwrap().rows, vec![r0]);
    fs::write(&p, "t,px\n1,2\n").unwrap();
    assert!(matches!(*read_states_csv(&p).unwrap_err().kind, ReadErrorKind::MissingColumn(_)));
}
