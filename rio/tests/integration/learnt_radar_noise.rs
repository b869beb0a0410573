//! The radar's noise learnt from its Doppler residuals (docs/rio-models.md, "Radar noise
//! from the data"), end to end: the simulated mission with every sensor two and three times
//! as noisy as the simulator's defaults, run as a user runs it (the estimator's defaults,
//! from rest). At twice the noise the angular noise is learnt to within 10 % (residuals
//! about each scan's own fit read about 1.4 of the true 2 here: a fit of noisy directions
//! absorbs part of their noise), and the flight ends within 1.5 % of its path; at three
//! times, within 2 %.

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

/// Three times the noise is beyond the bias-compensated model's first-order attenuation
/// (it models the angular variance up to four times the configured, and drifted 2.6 and
/// 3.9 % on these seeds): once the learnt level has been past six times the configured
/// variance for a second, the Doppler update is direction-calibrated (docs/rio-models.md,
/// "Beyond the first order"). At the default noise it never is.
#[test]
fn three_times_the_angular_noise_hands_over_to_the_direction_calibrated_update() {
    for (seed, scale) in [(1, 3.0), (2, 3.0), (1, 1.0)] {
        let config = scale_sensor_noise(&SimConfig { seed, ..SimConfig::default() }, scale).unwrap();
        let sim = simulate(&config).unwrap();
        let mut estimator = RioConfig::default();
        estimator.doppler_unwrap.unambiguous_velocity_m_s = Some(sim.config.radar.max_unambiguous_velocity_m_s);
        let reference = Some(sim.ground_truth[0]);
        let out = run(&sim.records(), &estimator, &sim.extrinsics, Start::Rest { reference }).unwrap();
        let calibrated = out.scans.iter().filter(|s| s.value("direction_calibrated") == Some(1.0)).count();
        let errors = position_errors(&out.estimates, &sim.ground_truth);
        let path: f64 = sim.ground_truth.windows(2).map(|w| (w[1].position - w[0].position).norm()).sum();
        let drift = errors.last().unwrap().1.norm() / path;
        eprintln!(
            "seed {seed}, noise x{scale}: {calibrated} of {} scans direction-calibrated, final drift {:.2} %",
            out.scans.len(),
            100.0 * drift
        );
        if scale > 1.0 {
            assert!(calibrated > out.scans.len() / 2, "seed {seed}: {calibrated} scans direction-calibrated");
            assert!(drift < 0.02, "seed {seed}: final drift {:.2} %", 100.0 * drift);
        } else {
            assert_eq!(calibrated, 0, "seed {seed} at the default noise");
        }
    }
}
