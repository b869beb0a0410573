//! `rio run` starts on its own rest period when the IMU is noisier than the filter
//! is configured for (propeller vibration): the simulated mission with the IMU's
//! white noise at three times `rio::config::drone_imu_noise()`, run with the
//! default configuration, starts inside the simulated pre-take-off rest.

use rio::RioConfig;
use rio_batch::run::{run, Start};
use rio_sim::{simulate, SimConfig, Simulation};
use sensors::imu::{ImuNoise, RestDetector};
use sensors::Time;

/// The built-in mission with the IMU's white noise scaled from the filter's.
fn mission(seed: u64, noise_factor: Option<f64>) -> Simulation {
    let mut cfg = SimConfig { seed, ..SimConfig::default() };
    if let Some(k) = noise_factor {
        let drone = rio::config::drone_imu_noise();
        cfg.imu.noise = ImuNoise {
            accel_noise_density: k * drone.accel_noise_density,
            gyro_noise_density: k * drone.gyro_noise_density,
            ..cfg.imu.noise
        };
    }
    simulate(&cfg).expect("the built-in mission simulates")
}

/// When the simulated flight leaves its rest.
fn take_off(sim: &Simulation) -> Time {
    sim.start.plus_seconds(sim.config.mission.rest_s)
}

/// Runs with the default configuration from rest; returns when the estimates start.
fn first_estimate(sim: &Simulation) -> Time {
    let out = run(&sim.records(), &RioConfig::default(), &sim.extrinsics, Start::Rest { reference: None })
        .expect("the run completes");
    assert!(out.estimates.len() > sim.imu.len() / 2, "the run stopped early: {} estimates", out.estimates.len());
    out.estimates[0].t
}

fn assert_starts_in_rest(sim: &Simulation, what: &str) {
    let t0 = first_estimate(sim);
    let since_start = t0.seconds_since(sim.start);
    assert!(
        t0 < take_off(sim),
        "{what}: the first estimate is {since_start:.3} s after the start, take-off at {:.1} s",
        sim.config.mission.rest_s
    );
    assert!(since_start >= RestDetector::default().min_duration_s, "{what}: starts at {since_start:.3} s");
}

#[test]
fn a_vibrating_imu_starts_on_its_own_rest() {
    let sim = mission(1, Some(3.0));
    assert_starts_in_rest(&sim, "IMU noise 3x the drone default");
}

#[test]
fn the_default_mission_starts_inside_its_rest() {
    let sim = mission(1, None);
    assert_starts_in_rest(&sim, "the default mission");
}

/// Where the detector ends the mission's rest, against the take-off.
#[test]
#[ignore]
fn measure_the_end_of_rest_on_the_mission() {
    let drone = rio::config::drone_imu_noise();
    for k in [None, Some(1.0), Some(3.0)] {
        for seed in 1..=10 {
            let sim = mission(seed, k);
            let rest = RestDetector::default().detect(&sim.imu, &drone);
            let end = rest.map(|r| r.end.seconds_since(take_off(&sim)));
            // As `rio run` searches: the first 2 s.
            let first: Vec<_> = sim.imu.iter().take_while(|s| s.t.seconds_since(sim.start) <= 2.0).copied().collect();
            let window = RestDetector::default().detect(&first, &drone).map(|r| r.end.seconds_since(sim.start));
            println!(
                "noise {k:?} seed {seed}: rest end - take-off {end:.3?}; in the first 2 s, rest ends at {window:.3?} s"
            );
        }
    }
    let sim = mission(1, None);
    for (s, t) in sim.imu.iter().zip(&sim.imu_truth).step_by(20).skip(25).take(15) {
        println!("{:.2} s: truth v_z {:.4} m/s", s.t.seconds_since(sim.start), t.velocity.z);
    }
}
