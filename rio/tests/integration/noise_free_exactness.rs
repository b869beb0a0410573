//! Conventions checked where the answer is exact: on a noise-free simulated flight without
//! clutter or aliasing, the Doppler-only estimator (both Doppler models, the compensated one
//! told that the directions are exact) reproduces the true trajectory to 3e-5 m. Every
//! frame, sign, time and gravity convention between the simulator and the estimator enters
//! these runs. The distance updates are exact when every association is right; the radar
//! cannot always tell a scatterer from its neighbour, which is what the rest of the error
//! is (docs/rio.md, "Where the error comes from").

use rio::config::DopplerModel;
use rio::{Ablation, RioConfig};
use rio_batch::run::{position_errors, run, Start};
use rio_sim::{simulate, Scenario, SimConfig, Simulation};

fn clean_flight() -> Simulation {
    clean_flight_with_seed(7)
}

fn clean_flight_with_seed(seed: u64) -> Simulation {
    let mut cfg = SimConfig::scenario(Scenario::Random, seed);
    cfg.random_flight.flight_s = 16.0;
    cfg.random_flight.hover_s = 1.0;
    cfg.noise_free = true;
    cfg.radar.clutter_fraction = 0.0;
    cfg.radar.max_unambiguous_velocity_m_s = 100.0;
    simulate(&cfg).expect("valid simulation config")
}

/// The largest position error over the flight, m.
fn max_error(sim: &Simulation, config: &RioConfig) -> f64 {
    let start = Start::Pose(sim.ground_truth[0]);
    let out = run(&sim.records(), config, &sim.extrinsics, start).expect("the run succeeds");
    let errors = position_errors(&out.estimates, &sim.ground_truth);
    assert!(errors.len() > 1000, "{} matched estimates", errors.len());
    errors.iter().map(|(_, e)| e.norm()).fold(0.0, f64::max)
}

fn exact_directions(mut c: RioConfig) -> RioConfig {
    c.radar.azimuth_sigma_deg = 0.0;
    c.radar.elevation_sigma_deg = 0.0;
    c
}

#[test]
fn doppler_only_is_exact_on_noise_free_data() {
    let sim = clean_flight();
    assert!(sim.stats.flight_length_m > 10.0);
    for model in [DopplerModel::PerPoint, DopplerModel::BiasCompensated, DopplerModel::DirectionCalibrated] {
        let mut config = exact_directions(RioConfig::default()).ablation(Ablation::DopplerOnly);
        config.updates.doppler_model = model;
        let e = max_error(&sim, &config);
        println!("{model:?}, Doppler only: max error {e:.2e} m over {:.1} m", sim.stats.flight_length_m);
        assert!(e < 1e-3, "{model:?}: max error {e} m");
    }
}

#[test]
fn trail_updates_stay_within_centimetres_on_noise_free_data() {
    let sim = clean_flight();
    let config = exact_directions(RioConfig::default()).ablation(Ablation::NoLandmarks);
    let e = max_error(&sim, &config);
    // Measured 1.8 cm: a bound on a known imperfection (see the module comment), so that
    // a convention error, which gives decimetres, cannot hide in it.
    println!("trails and Doppler: max error {e:.2e} m");
    assert!(e < 0.03, "max error {e} m");
}

/// Landmarks are exact when they are associated with their own scatterer; the radar cannot
/// always tell (a neighbour inside the gate on the scans where the landmark's scatterer is
/// missed). `[landmarks] retire_crowded` retires a landmark once two detections fall inside
/// its gate, and `consistency_window` one whose latest association costs add up too high.
/// Over eight clean flights: measured median 5 mm, worst 2.1 cm; with the crowding rule
/// alone the worst was 9 cm (seed 7, a neighbour never detected together with the
/// landmark's own scatterer), with neither rule median 4 cm and worst 16 cm.
#[test]
fn landmark_updates_are_mostly_exact_on_noise_free_data() {
    let mut worst: Vec<f64> = (1..=8)
        .map(|seed| {
            let sim = clean_flight_with_seed(seed);
            let e = max_error(&sim, &exact_directions(RioConfig::default()).ablation(Ablation::NoTrails));
            println!("seed {seed}, landmarks and Doppler: max error {e:.2e} m");
            e
        })
        .collect();
    worst.sort_by(f64::total_cmp);
    let median = 0.5 * (worst[3] + worst[4]);
    assert!(median < 0.01, "median of the largest errors {median} m");
    assert!(worst[7] < 0.05, "largest error {} m", worst[7]);
}

#[test]
fn the_full_estimator_stays_within_centimetres_on_noise_free_data() {
    let sim = clean_flight();
    let e = max_error(&sim, &exact_directions(RioConfig::default()));
    println!("full estimator: max error {e:.2e} m");
    assert!(e < 0.03, "max error {e} m");
}
