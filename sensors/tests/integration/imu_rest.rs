//! The rest detector on synthetic streams: vibrating, noise-free and datasheet-noise
//! rests ending in a take-off, motions that are not rest, and its errors.

use nalgebra::Vector3;
use sensors::imu::{ImuNoise, InitError, RestDetector, RestPeriod, RestSensor, StretchEnd, GRAVITY_MAGNITUDE};
use sensors::trajectory::{NoisyImu, SinusoidTrajectory};
use sensors::{ImuSample, Time};

const RATE: f64 = 200.0;
const TAKE_OFF_S: f64 = 2.0;
/// The climb of the take-offs, m/s^2.
const CLIMB: f64 = 0.5;
/// The climb under 3x the drone noise: 0.5 m/s^2 is at the limit of what that noise
/// resolves (docs/imu.md), a real take-off's first second is this or more.
const CLIMB_VIBRATING: f64 = 1.0;

/// The filter's drone noise (rio::config::drone_imu_noise), which sensors cannot depend on.
fn drone_noise() -> ImuNoise {
    ImuNoise { accel_noise_density: 0.03, gyro_noise_density: 0.003, ..ImuNoise::default() }
}

/// Three times the drone noise: an airframe vibrating more than configured.
fn vibrating_noise() -> ImuNoise {
    let d = drone_noise();
    ImuNoise { accel_noise_density: 3.0 * d.accel_noise_density, gyro_noise_density: 3.0 * d.gyro_noise_density, ..d }
}

/// `secs` of samples reading specific force `f(t)` and rate `w(t)` (t in s), plus
/// `noise` and small biases.
fn stream(
    noise: ImuNoise,
    secs: f64,
    seed: u64,
    f: impl Fn(f64) -> Vector3<f64>,
    w: impl Fn(f64) -> Vector3<f64>,
) -> Vec<ImuSample> {
    let mut imu = NoisyImu::new(noise, Vector3::new(0.03, -0.02, 0.05), Vector3::new(2e-3, -1e-3, 3e-3), seed);
    (0..=(secs * RATE) as i64)
        .map(|k| {
            let t = k as f64 / RATE;
            let ideal = ImuSample { t: Time::from_nanos(k * 5_000_000), accel: f(t), gyro: w(t) };
            imu.corrupt(&ideal, 1.0 / RATE)
        })
        .collect()
}

fn level(t: f64, vertical: impl Fn(f64) -> f64) -> Vector3<f64> {
    Vector3::new(0.0, 0.0, GRAVITY_MAGNITUDE + vertical(t))
}

/// Rest, then a climb at `climb` m/s^2 from TAKE_OFF_S.
fn rest_then_climb(noise: ImuNoise, climb: f64, seed: u64) -> Vec<ImuSample> {
    let step = |t: f64| if t >= TAKE_OFF_S { climb } else { 0.0 };
    stream(noise, 8.0, seed, |t| level(t, step), |_| Vector3::zeros())
}

fn seconds(samples: &[ImuSample], t: Time) -> f64 {
    t.seconds_since(samples[0].t)
}

/// The rest starts at the first sample and ends within 0.2 s before the take-off
/// (the guard of one 0.1 s sub-window before the first window that moved, and one
/// window of uncertainty).
fn assert_ends_before_take_off(samples: &[ImuSample], rest: &RestPeriod, what: &str) {
    let end = seconds(samples, rest.end);
    assert_eq!(rest.first, 0, "{what}");
    assert!((TAKE_OFF_S - 0.21..TAKE_OFF_S).contains(&end), "{what}: rest ends at {end} s, take-off at {TAKE_OFF_S} s");
}

#[test]
fn vibrating_rest_ends_at_the_take_off() {
    // The per-sample detector found no rest here: 1.27 m/s^2 per sample against 0.44.
    for seed in 1..=20 {
        let samples = rest_then_climb(vibrating_noise(), CLIMB_VIBRATING, seed);
        let rest = RestDetector::default().detect(&samples, &drone_noise()).unwrap();
        assert_ends_before_take_off(&samples, &rest, &format!("seed {seed}"));
    }
}

#[test]
fn noise_free_rest_ends_at_the_take_off() {
    let samples = rest_then_climb(ImuNoise::zero(), CLIMB, 0);
    for configured in [ImuNoise::zero(), ImuNoise::default(), drone_noise()] {
        let rest = RestDetector::default().detect(&samples, &configured).unwrap();
        assert_ends_before_take_off(&samples, &rest, &format!("configured {configured:?}"));
    }
}

#[test]
fn datasheet_noise_rest_ends_at_the_take_off() {
    for seed in 1..=5 {
        let samples = rest_then_climb(ImuNoise::default(), CLIMB, seed);
        for configured in [ImuNoise::default(), drone_noise()] {
            let rest = RestDetector::default().detect(&samples, &configured).unwrap();
            assert_ends_before_take_off(&samples, &rest, &format!("seed {seed}, configured {configured:?}"));
        }
    }
}

#[test]
fn a_long_vibrating_rest_is_found_whole() {
    // False breaks: a stationary stretch cut short by noise alone.
    for seed in 1..=20 {
        let samples = stream(vibrating_noise(), 10.0, seed, |t| level(t, |_| 0.0), |_| Vector3::zeros());
        let rest = RestDetector::default().detect(&samples, &drone_noise()).unwrap();
        assert_eq!((rest.first, rest.last), (0, samples.len() - 1), "seed {seed}");
    }
}

#[test]
fn a_gentle_take_off_after_rest_is_not_rest() {
    // Thrust ramping up at 0.5 m/s^3 from TAKE_OFF_S under the drone noise: the mean
    // moves from zero, so the motion is resolved late (measured -0.2 to +0.4 s over
    // these seeds), but the rest stops before the climb is 0.06 m/s fast (0.5 s).
    let ramp = |t: f64| 0.5 * (t - TAKE_OFF_S).max(0.0);
    for seed in 1..=10 {
        let samples = stream(drone_noise(), 5.0, seed, |t| level(t, ramp), |_| Vector3::zeros());
        let rest = RestDetector::default().detect(&samples, &drone_noise()).unwrap();
        let late = seconds(&samples, rest.end) - TAKE_OFF_S;
        assert_eq!(rest.first, 0);
        assert!(late < 0.5, "seed {seed}: rest ends {late:.3} s after the take-off");
    }
}

#[test]
fn a_gentle_take_off_from_the_start_is_not_rest() {
    let ramp = |t: f64| 0.5 * t;
    for seed in 1..=5 {
        let samples = stream(drone_noise(), 5.0, seed, |t| level(t, ramp), |_| Vector3::zeros());
        let err = RestDetector::default().detect(&samples, &drone_noise()).unwrap_err();
        let InitError::NoRestPeriod { ended, .. } = err else { panic!("seed {seed}: {err:?}") };
        // Short stretches end in motion; one that lasts is not at g.
        let broke = matches!(
            ended,
            StretchEnd::Moved { sensor: RestSensor::Accelerometer, .. } | StretchEnd::NotGravity { .. }
        );
        assert!(broke, "seed {seed}: {err}");
    }
}

#[test]
fn a_slow_steady_rotation_is_not_rest() {
    // Yawing at 0.05 rad/s: level and still, but turning faster than a gyro bias.
    for noise in [ImuNoise::default(), drone_noise()] {
        let samples = stream(noise, 5.0, 3, |t| level(t, |_| 0.0), |_| Vector3::new(0.0, 0.0, 0.05));
        let err = RestDetector::default().detect(&samples, &noise).unwrap_err();
        let InitError::NoRestPeriod { longest_s, ended: StretchEnd::Rotating { rate, allowed }, .. } = err else {
            panic!("{err:?}")
        };
        assert!(longest_s > 4.9 && (rate - 0.05).abs() < 0.01 && allowed < rate, "{err}");
        assert!(err.to_string().contains("mean angular rate is 0.05"), "{err}");
    }
}

#[test]
fn a_slow_roll_is_not_rest() {
    // Rolling at 0.05 rad/s: gravity turns in the body frame, the mean specific force moves.
    let g = GRAVITY_MAGNITUDE;
    let f = |t: f64| Vector3::new(0.0, g * (0.05 * t).sin(), g * (0.05 * t).cos());
    for seed in 1..=5 {
        let samples = stream(ImuNoise::default(), 5.0, seed, f, |_| Vector3::new(0.05, 0.0, 0.0));
        let err = RestDetector::default().detect(&samples, &ImuNoise::default()).unwrap_err();
        assert!(matches!(err, InitError::NoRestPeriod { .. }), "seed {seed}: {err:?}");
    }
}

#[test]
fn no_rest_gives_what_it_saw() {
    let mut imu = NoisyImu::new(drone_noise(), Vector3::zeros(), Vector3::zeros(), 1);
    let moving = imu.samples(&SinusoidTrajectory::agile(), Time::ZERO, RATE, 10.0);
    let err = RestDetector::default().detect(&moving, &drone_noise()).unwrap_err();
    let InitError::NoRestPeriod { needed_s, longest_s, longest_from_s, ended } = err else { panic!("{err:?}") };
    assert_eq!(needed_s, 1.0);
    assert!(longest_s < 1.0 && (0.0..10.0).contains(&longest_from_s), "{err}");
    let StretchEnd::Moved { moved_by, within_s, allowed, .. } = ended else { panic!("{err:?}") };
    assert!(moved_by > allowed && allowed > 0.0 && within_s > 0.0, "{err}");
    let text = err.to_string();
    assert!(text.starts_with("no rest period of 1.00 s found: the longest stationary stretch lasts"), "{text}");
    assert!(text.contains("moved by") && text.contains("allowed"), "{text}");
}

#[test]
fn a_short_rest_is_not_enough() {
    let samples = stream(drone_noise(), 0.6, 2, |t| level(t, |_| 0.0), |_| Vector3::zeros());
    let err = RestDetector::default().detect(&samples, &drone_noise()).unwrap_err();
    let InitError::NoRestPeriod { longest_s, ended: StretchEnd::EndOfData, .. } = err else { panic!("{err:?}") };
    assert!((longest_s - 0.6).abs() < 0.01, "{err}");
    assert!(err.to_string().contains("then the samples end"), "{err}");
}

#[test]
fn unordered_and_too_few_samples_are_errors() {
    let samples = stream(drone_noise(), 2.0, 2, |t| level(t, |_| 0.0), |_| Vector3::zeros());
    let detector = RestDetector::default();
    assert_eq!(detector.detect(&samples[..1], &drone_noise()).unwrap_err(), InitError::TooFewSamples(1));
    let mut unordered = samples.clone();
    unordered.swap(3, 4);
    assert_eq!(detector.detect(&unordered, &drone_noise()).unwrap_err(), InitError::UnorderedSamples(4));
    let bad = RestDetector { window_s: 0.0, ..detector };
    assert!(matches!(bad.detect(&samples, &drone_noise()), Err(InitError::InvalidSettings(_))));
}

/// The numbers in docs/imu.md ("Rest detection, measured"), over 200 seeds at 3x
/// the drone noise: `cargo test --release -p rio-sensors --test imu_rest -- --ignored --nocapture`.
#[test]
#[ignore]
fn measure_false_breaks_and_the_end_of_rest() {
    let seeds = 1..=200u64;
    for (chi2, window_s) in [(20.0, 0.1), (25.0, 0.1), (30.0, 0.1), (40.0, 0.1), (25.0, 0.05), (25.0, 0.2)] {
        let detector = RestDetector { shift_chi2: chi2, window_s, ..RestDetector::default() };
        let broken = seeds
            .clone()
            .filter(|&seed| {
                let samples = stream(vibrating_noise(), 10.0, seed, |t| level(t, |_| 0.0), |_| Vector3::zeros());
                detector.detect(&samples, &drone_noise()).map_or(true, |r| r.last != samples.len() - 1)
            })
            .count();
        print!("chi2 {chi2}, window {window_s} s: 10 s rests cut short {broken}/200;");
        for climb in [0.5, 1.0] {
            let ends: Vec<f64> = seeds
                .clone()
                .map(|seed| {
                    let samples = rest_then_climb(vibrating_noise(), climb, seed);
                    let rest = detector.detect(&samples, &drone_noise());
                    rest.map_or(f64::NAN, |r| seconds(&samples, r.end) - TAKE_OFF_S)
                })
                .collect();
            let count = |f: &dyn Fn(f64) -> bool| ends.iter().filter(|e| f(**e)).count();
            print!(
                " climb {climb}: rest ends > 0.2 s before {}, 0.1-0.2 s before {}, 0-0.1 s before {}, after {} (> 0.25 s {}), no rest {};",
                count(&|e| e < -0.21),
                count(&|e| (-0.21..-0.1).contains(&e)),
                count(&|e| (-0.1..=0.0).contains(&e)),
                count(&|e| e > 0.0),
                count(&|e| e > 0.25),
                count(&|e| e.is_nan())
            );
        }
        println!();
    }
}
