//! The radar's noise learnt from its Doppler residuals (docs/rio-models.md, "Radar noise
//! from the data"), end to end: the simulated mission with every sensor twice as noisy as
//! the simulator's defaults, run as a user runs it (the estimator's defaults, from rest).
//! The angular noise is learnt to within 10 % (residuals about each scan's own fit read
//! about 1.4 of the true 2 here: a fit of noisy directions absorbs part of their noise),
//! and the flight ends within 1.5 % of its path.

use rio::RioConfig;
use rio_batch::run::{position_errors, run, Start};
use rio_sim::{scale_sensor_noise, simulate, SimConfig};

#[test]
fn twice_the_angular_noise_is_learnt_and_corrected() {
    for seed in [1, 2] {
        let config = scale_sensor_noise(&SimConfig { seed, ..SimConfig::default() }, 2.0).unwrap();
        let sim = simulate(&config).unwrap();
        let mut estimator = RioConfig::default();
        estimator.doppler_unwrap.unambiguous_velocity_m_s = Some(sim.config.radar.max_unambiguous_velocity_m_s);
        let reference = Some(sim.ground_truth[0]);
        let out = run(&sim.records(), &estimator, &sim.extrinsics, Start::Rest { reference }).unwrap();
        let ratio = out.scans.iter().rev().find_map(|s| s.value("learnt_angle_scale")).unwrap();
        let errors = position_errors(&out.estimates, &sim.ground_truth);
        let path: f64 = sim.ground_truth.windows(2).map(|w| (w[1].position - w[0].position).norm()).sum();
        let drift = errors.last().unwrap().1.norm() / path;
        eprintln!("seed {seed}: learnt angular noise x{ratio:.3} (truth x2), final drift {:.2} %", 100.0 * drift);
        assert!((ratio / 2.0 - 1.0).abs() < 0.1, "seed {seed}: learnt x{ratio:.3}");
        assert!(drift < 0.015, "seed {seed}: final drift {:.2} %", 100.0 * drift);
    }
}
