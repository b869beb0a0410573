//! The lever arm's velocity `ω × t_IR` reads the gyro's mean over 50 ms centred on the scan
//! (`scan_imu.rate_window_s`; docs/rio-models.md, "The IMU at a scan"). From the one gyro
//! sample at the scan, a consumer gyro's noise (0.03 rad/s per sample at 0.003 rad/s/√Hz)
//! sits in both the prediction and the Jacobian, errors in the variables that pull the
//! estimated translation towards the IMU's origin: on seeds 1–4 of the mission with the
//! simulated IMU as noisy as the defaults assume, by 50, 71, 37 and 41 % of `t_IR` (mean
//! 50 %); with the window by 22, 44, −8 and −5 % (mean 13 %).

use rio::RioConfig;
use rio_batch::run::{run, Start};
use rio_batch::EstimatorNoise;
use rio_sim::{simulate, SimConfig};

#[test]
fn a_consumer_gyro_does_not_pull_the_translation_towards_the_imu() {
    let mut pulls = Vec::new();
    for seed in 1..=4 {
        let mut cfg = SimConfig { seed, ..SimConfig::default() };
        cfg.imu.noise = RioConfig::default().imu;
        let sim = simulate(&cfg).unwrap();
        let config = EstimatorNoise::Defaults.apply(&sim.config, RioConfig::default());
        let out = run(&sim.records(), &config, &sim.extrinsics, Start::Rest { reference: None }).unwrap();
        let t = sim.extrinsics.translation;
        // The error's share along the true lever arm: −1 would be all the way to the IMU.
        let pull = (out.final_extrinsics.translation - t).dot(&t) / t.norm_squared();
        println!("seed {seed}: translation error along t_IR {:+.0} % of it", pull * 100.0);
        pulls.push(pull);
    }
    let mean = pulls.iter().sum::<f64>() / pulls.len() as f64;
    assert!(mean > -0.3, "the translation ends {:.0} % of the way to the IMU on average", -mean * 100.0);
}
