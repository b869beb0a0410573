//! The barometer stage (rio::stages::barometer) inside the estimator, at rest on an exact
//! IMU: the offset takes up the barometer's unknown reference, a gust beyond the gate is
//! rejected and counted, and a pressure that changes for good re-anchors the offset
//! instead of moving the height.

use eskf::Time;
use nalgebra::Vector3;
use rio::stages::barometer::{BarometerConfig, BarometerStage};
use rio::{RioConfig, RioEstimator};
use sensors::baro::{pressure_pa, SEA_LEVEL_PA};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::{BaroSample, Extrinsics, ImuSample};

const IMU_HZ: i64 = 200;
const BARO_EVERY: i64 = 4; // 50 Hz

fn imu(k: i64) -> ImuSample {
    ImuSample { t: Time(k * 1_000_000_000 / IMU_HZ), accel: Vector3::new(0.0, 0.0, 9.81), gyro: Vector3::zeros() }
}

/// Runs `seconds` at rest, the barometer reading `height(t)` (m above the level of
/// 101325 Pa). Returns the estimator, (t, height estimate) per fused window, and the
/// windows accepted and rejected.
fn at_rest(seconds: f64, height: impl Fn(f64) -> f64) -> (RioEstimator, Vec<(f64, f64)>, usize, usize) {
    let first = imu(0);
    let init = init_from_state(first.t, ImuState::default(), &InitSigmas::default());
    let mut est = RioEstimator::new(RioConfig::default(), &init, first, &Extrinsics::identity()).unwrap();
    let handle = est.add_sensor_stage(BarometerStage::new(BarometerConfig::default())).unwrap();
    let (mut heights, mut accepted, mut rejected) = (Vec::new(), 0, 0);
    for k in 1..=(seconds * IMU_HZ as f64) as i64 {
        let s = imu(k);
        if k % BARO_EVERY == 0 {
            let t = s.t.as_secs_f64();
            est.push_sample(&handle, s.t, BaroSample { t: s.t, pressure_pa: pressure_pa(height(t), SEA_LEVEL_PA) });
        }
        est.push_imu(s).unwrap();
        for r in est.take_sample_reports() {
            accepted += r.stage.updates.accepted;
            rejected += r.stage.updates.rejected;
            heights.push((r.t.as_secs_f64(), est.imu_state().p.z));
        }
    }
    (est, heights, accepted, rejected)
}

#[test]
fn the_offset_takes_up_the_unknown_reference() {
    // The barometer says 3 m while the vehicle rests at 0: the height stays at 0.
    let (est, heights, accepted, rejected) = at_rest(10.0, |_| 3.0);
    let worst = heights.iter().map(|(_, z)| z.abs()).fold(0.0, f64::max);
    assert!(worst < 1e-6, "height moved {worst} m");
    assert_eq!(rejected, 0);
    // One update per 0.2 s window (11 samples at 50 Hz), the first anchors the offset.
    assert!((40..=46).contains(&accepted), "{accepted} updates");
    let offset = est.sensor_stage::<BarometerStage>().unwrap().offset().unwrap();
    assert!((est.filter().state().get(offset).unwrap() - 3.0).abs() < 1e-6);
}

#[test]
fn a_gust_beyond_the_gate_is_rejected_and_counted() {
    // Resting 10 s; at 5 s a 4 m gust for 1 s.
    let gust = |t: f64| if (5.0..6.0).contains(&t) { 4.0 } else { 0.0 };
    let (_, heights, _, rejected) = at_rest(10.0, gust);
    // The windows inside the gust, and those it overlaps enough.
    assert!((4..=7).contains(&rejected), "{rejected} windows rejected");
    let worst = heights.iter().map(|(_, z)| z.abs()).fold(0.0, f64::max);
    assert!(worst < 0.05, "the gust moved the height {worst} m");
}

#[test]
fn a_lasting_change_re_anchors_the_offset() {
    // At 4 s the pressure changes for good (a door closed): 6 m. After reset_after_s of
    // rejections the offset is anchored afresh and the updates resume.
    let step = |t: f64| if t >= 4.0 { 6.0 } else { 0.0 };
    let (est, heights, _, rejected) = at_rest(12.0, step);
    let after: Vec<_> = heights.iter().filter(|(t, _)| *t > 8.0).collect();
    assert!(after.iter().all(|(_, z)| z.abs() < 0.1), "{after:?}");
    // 2 s of rejected 0.22 s windows, then the new anchor.
    assert!((9..=12).contains(&rejected), "{rejected} windows rejected");
    let offset = est.sensor_stage::<BarometerStage>().unwrap().offset().unwrap();
    assert!((est.filter().state().get(offset).unwrap() - 6.0).abs() < 0.1);
}
