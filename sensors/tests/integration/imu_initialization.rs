//! Initialisation at rest (level, tilted), its failure modes, and from a given state.

use nalgebra::{UnitQuaternion, Vector3};
use sensors::imu::{
    init_from_rest, init_from_state, ImuNoise, ImuState, InitError, InitSigmas, RestInitConfig, IDX_BA, IDX_BG, IDX_P,
    IDX_THETA,
};
use sensors::trajectory::{NoisyImu, SinusoidTrajectory, Stationary};
use sensors::{ImuSample, Time};

const RATE: f64 = 200.0;

fn rest_samples(q: UnitQuaternion<f64>, b_a: Vector3<f64>, b_g: Vector3<f64>, secs: f64, seed: u64) -> Vec<ImuSample> {
    let mut imu = NoisyImu::new(ImuNoise::default(), b_a, b_g, seed);
    imu.samples(&Stationary::new(Vector3::zeros(), q), Time::from_nanos(1_000_000_000), RATE, secs)
}

/// The world "up" direction seen in the body frame: what rest can observe of attitude.
fn up_in_body(q: &UnitQuaternion<f64>) -> Vector3<f64> {
    q.inverse_transform_vector(&Vector3::z())
}

#[test]
fn level_rest_gives_level_attitude_gyro_bias_and_a_fitting_covariance() {
    let b_a = Vector3::new(0.05, -0.03, 0.08);
    let b_g = Vector3::new(3e-3, -2e-3, 1e-3);
    let samples = rest_samples(UnitQuaternion::identity(), b_a, b_g, 3.0, 5);
    let (init, period) = init_from_rest(&samples, &ImuNoise::default(), &RestInitConfig::default()).unwrap();
    assert_eq!((period.first, period.last), (0, samples.len() - 1));
    assert_eq!(init.t, samples.last().unwrap().t);
    let x = init.state;
    let p = init.covariance;
    // Tilt error is the horizontal accel bias over g (unobservable at rest), inside 3 sigma.
    let (roll, pitch, yaw) = x.q.euler_angles();
    assert!(yaw.abs() < 1e-12);
    assert!(roll.abs() < 3.0 * p[(IDX_THETA, IDX_THETA)].sqrt(), "roll {roll}");
    assert!(pitch.abs() < 3.0 * p[(IDX_THETA + 1, IDX_THETA + 1)].sqrt(), "pitch {pitch}");
    // Roll/pitch tight (about accel_bias_sigma / g), yaw loose (the prior).
    let s_roll = p[(IDX_THETA, IDX_THETA)].sqrt();
    assert!((0.005..0.02).contains(&s_roll), "roll sigma {s_roll}");
    // Yaw is the rotation about the body-frame up direction: it keeps its prior.
    let up = up_in_body(&x.q);
    let p_tt = p.fixed_view::<3, 3>(IDX_THETA, IDX_THETA);
    assert!(((up.transpose() * p_tt * up)[0].sqrt() - 1.0).abs() < 1e-9);
    // Vertical accel bias is observed, horizontal stays at its prior.
    assert!((x.b_a.z - b_a.z).abs() < 3e-3, "b_a {:?}", x.b_a);
    assert!(p[(IDX_BA + 2, IDX_BA + 2)].sqrt() < 3e-3);
    assert!((p[(IDX_BA, IDX_BA)].sqrt() - 0.1).abs() < 1e-3);
    // Horizontal bias and tilt are one unknown: only y = [u]x dtheta + db_a (what the
    // mean specific force measures, u = body-frame gravity reaction) is tight.
    let u = up * 9.81;
    let y = |k: usize| {
        let mut h = nalgebra::SMatrix::<f64, 1, 15>::zeros();
        let row = eskf::so3::hat(&u).row(k).clone_owned();
        h.fixed_view_mut::<1, 3>(0, IDX_THETA).copy_from(&row);
        h[(0, IDX_BA + k)] = 1.0;
        (h * p * h.transpose())[0].sqrt()
    };
    for k in 0..3 {
        assert!(y(k) < 3e-3, "observed combination {k}: sigma {}", y(k));
    }
    // Gyro bias: the mean rate, with sigma = sample sigma / sqrt(N).
    let sg = p[(IDX_BG, IDX_BG)].sqrt();
    let expected = ImuNoise::default().gyro_sample_sigma(RATE) / (samples.len() as f64).sqrt();
    assert!((sg / expected - 1.0).abs() < 0.15, "gyro bias sigma {sg} vs {expected}");
    assert!((x.b_g - b_g).norm() < 4.0 * sg * 3f64.sqrt());
    assert_eq!(x.p, Vector3::zeros());
    assert_eq!(x.v, Vector3::zeros());
    assert!(p[(IDX_P, IDX_P)] > 0.0 && p[(IDX_P, IDX_P)] < 1e-5);
    assert!(p.symmetric_eigenvalues().min() > 0.0);
}

#[test]
fn tilted_rest_recovers_roll_and_pitch() {
    for (roll, pitch, yaw) in [(0.3, -0.2, 1.0), (-0.6, 0.5, -2.0), (0.0, 1.2, 0.4), (2.5, 0.1, 0.0)] {
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let samples = rest_samples(q, Vector3::zeros(), Vector3::new(1e-3, 2e-3, -1e-3), 2.0, 9);
        let (init, _) = init_from_rest(&samples, &ImuNoise::default(), &RestInitConfig::default()).unwrap();
        let (r, p, y) = init.state.q.euler_angles();
        assert!(y.abs() < 1e-12);
        // Unbiased accelerometer: only the white noise averaged over 400 samples remains.
        let tilt_err = up_in_body(&init.state.q).angle(&up_in_body(&q));
        assert!(tilt_err < 5e-4, "tilt error {tilt_err} for roll {roll} pitch {pitch}: got {r} {p}");
        assert!((r - roll).abs() < 1e-3 && (p - pitch).abs() < 1e-3, "{r} {p}");
    }
}

#[test]
fn rest_then_motion_uses_the_rest_only() {
    let noise = ImuNoise::default();
    let mut samples = rest_samples(UnitQuaternion::identity(), Vector3::zeros(), Vector3::zeros(), 2.0, 4);
    let t_rest_end = samples.last().unwrap().t;
    let mut imu = NoisyImu::new(noise, Vector3::zeros(), Vector3::zeros(), 8);
    let flight = imu.samples(&SinusoidTrajectory::agile(), t_rest_end.plus_seconds(0.005), RATE, 5.0);
    samples.extend(flight);
    let (init, period) = init_from_rest(&samples, &noise, &RestInitConfig::default()).unwrap();
    assert_eq!(period.first, 0);
    assert!(period.end <= t_rest_end.plus_seconds(0.05), "rest ran into the motion: {:?}", period.end);
    assert!(period.end.seconds_since(period.start) >= 1.0);
    assert_eq!(init.t, period.end);
}

#[test]
fn no_rest_is_a_clear_error() {
    let noise = ImuNoise::default();
    let mut imu = NoisyImu::new(noise, Vector3::zeros(), Vector3::zeros(), 1);
    let moving = imu.samples(&SinusoidTrajectory::agile(), Time::ZERO, RATE, 10.0);
    let err = init_from_rest(&moving, &noise, &RestInitConfig::default()).unwrap_err();
    match err {
        InitError::NoRestPeriod { needed_s, longest_s, .. } => {
            assert_eq!(needed_s, 1.0);
            assert!(longest_s < 1.0);
        }
        e => panic!("unexpected {e:?}"),
    }
    assert!(err.to_string().contains("no rest period"));

    // A pause shorter than the minimum is not enough.
    let short = rest_samples(UnitQuaternion::identity(), Vector3::zeros(), Vector3::zeros(), 0.5, 2);
    assert!(matches!(init_from_rest(&short, &noise, &RestInitConfig::default()), Err(InitError::NoRestPeriod { .. })));
    assert_eq!(
        init_from_rest(&short[..1], &noise, &RestInitConfig::default()).unwrap_err(),
        InitError::TooFewSamples(1)
    );
    let mut unordered = short.clone();
    unordered.swap(3, 4);
    assert_eq!(
        init_from_rest(&unordered, &noise, &RestInitConfig::default()).unwrap_err(),
        InitError::UnorderedSamples(4)
    );
}

#[test]
fn noise_free_rest_still_gives_a_positive_definite_covariance() {
    let samples: Vec<_> = (0..400)
        .map(|k| ImuSample {
            t: Time::from_nanos(k * 5_000_000),
            accel: Vector3::new(0.0, 0.0, 9.81),
            gyro: Vector3::zeros(),
        })
        .collect();
    let (init, _) = init_from_rest(&samples, &ImuNoise::default(), &RestInitConfig::default()).unwrap();
    assert_eq!(init.state.q, UnitQuaternion::identity());
    assert!(init.covariance.symmetric_eigenvalues().min() > 0.0);
}

#[test]
fn from_a_given_state_uses_the_sigmas() {
    let state = ImuState { p: Vector3::new(1.0, 2.0, 3.0), ..ImuState::default() };
    let sig = InitSigmas { velocity: Vector3::new(0.1, 0.2, 0.3), ..InitSigmas::default() };
    let init = init_from_state(Time::from_nanos(42), state, &sig);
    assert_eq!(init.t, Time::from_nanos(42));
    assert_eq!(init.state, state);
    assert!((init.covariance[(7, 7)] - 0.04).abs() < 1e-15);
    assert_eq!(init.covariance[(0, 0)], 1e-4);
    assert_eq!(
        init.covariance - sensors::imu::ImuMatrix::from_diagonal(&init.covariance.diagonal()),
        sensors::imu::ImuMatrix::zeros()
    );
}
