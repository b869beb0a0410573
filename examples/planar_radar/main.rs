//! A second radar kind end to end: an automotive-style radar that measures range,
//! azimuth and Doppler but no elevation (every point has z = 0 in its frame), plugged
//! into rio's estimator as a scan stage of its own. The stage (planar_doppler_stage.rs)
//! runs one new measurement model, the planar Doppler (planar_doppler.rs); the estimator
//! (`rio::RioEstimator`) does the rest: IMU propagation, the extrinsics, preprocessing,
//! the scans' timing, the report. The data come from the project's simulator (radar.rs).
//! docs/plugin-radar.md walks through it.
//!
//!     cargo run --release --example planar_radar
//!
//! The same simulated flight runs with the planar Doppler stage, with rio's own (3-D)
//! Doppler stage in its place, and with no stage at all (the IMU alone); for reference,
//! rio's Doppler stage also runs on the scans before their elevations were dropped.
//!
//! What the Dopplers cannot see: position and yaw (as with any Doppler-only RIO), and
//! the velocity along the radar plane's normal at each instant. Mounted level, that
//! normal is always vertical and the vertical velocity is never observed; pitched 45°
//! (the paper's mounting, kept here) the normal turns with the yaw, so over a flight
//! every direction is seen.

mod planar_doppler;
mod planar_doppler_stage;
mod radar;

use nalgebra::Vector3;
use planar_doppler_stage::{PlanarDopplerConfig, PlanarDopplerStage, NAME};
use rio::config::DopplerModel;
use rio::estimator::ScanStage;
use rio::stages::{DopplerStage, DopplerStageConfig};
use rio::{RioConfig, RioEstimator, ScanReport};
use rio_sim::{simulate, Simulation};
use sensors::imu::{init_from_state, ImuState, InitSigmas};
use sensors::RadarScan;

type Outcome<T> = Result<T, Box<dyn std::error::Error>>;

/// One run of the estimator over the flight, and its errors against the truth.
struct Run {
    estimator: RioEstimator,
    scans: Vec<ScanReport>,
    velocity_rmse: f64,
    position_rmse: f64,
    final_velocity_error: f64,
    final_position_error: Vector3<f64>,
}

fn main() -> Outcome<()> {
    let sim = simulate(&radar::sim_config(1))?;
    let scans: Vec<_> = sim.scans.iter().map(radar::project_to_plane).collect();
    let config = estimator_config();
    let beam = radar::BEAM_HALF_ELEVATION_DEG.to_radians();
    let planar_stage = PlanarDopplerStage::new(PlanarDopplerConfig::from_config(&config, beam));
    let doppler_stage = DopplerStage::new(DopplerStageConfig::from_config(&config));
    let reference = reference_config(&config);
    let reference_stage = DopplerStage::new(DopplerStageConfig::from_config(&reference));
    let mut planar = run(&sim, &scans, &config, vec![Box::new(planar_stage)])?;
    let doppler = run(&sim, &scans, &config, vec![Box::new(doppler_stage)])?;
    let imu_alone = run(&sim, &scans, &config, Vec::new())?;
    let with_elevation = run(&sim, &sim.scans, &reference, vec![Box::new(reference_stage)])?;

    print_header(&sim, scans.len());
    let flown = sim.stats.flight_length_m;
    print_errors("planar_doppler", &planar, flown);
    print_errors("doppler", &doppler, flown);
    print_errors("none (the IMU alone)", &imu_alone, flown);
    print_errors("3-D scans: doppler", &with_elevation, flown);
    println!("  (the last for reference: rio's Doppler stage, per point, on the scans with their elevations)");
    print_planar_stage(&planar, &sim);
    print_doppler_stage(&doppler);
    planar.estimator.covariance().check()?;
    Ok(())
}

fn print_header(sim: &Simulation, scans: usize) {
    let clutter = sim.stats.clutter_share() * 100.0;
    println!(
        "IMU + planar radar (no elevation, beam ±{} deg), {:.1} s, {:.1} m flown, {scans} scans, {} points ({clutter:.0} % clutter)",
        radar::BEAM_HALF_ELEVATION_DEG,
        sim.stats.duration_s,
        sim.stats.flight_length_m,
        sim.stats.points
    );
    let header = ["scan stages", "velocity RMSE", "final velocity err", "position RMSE", "final position err"];
    println!("  {:<22}  {:>13}  {:>18}  {:>13}  {:>18}", header[0], header[1], header[2], header[3], header[4]);
}

/// rio's defaults with the planar radar's field of view, Doppler noise and the mounting's
/// prior. The IMU noise stays rio's drone IMU (about 10x the simulated one): yaw is
/// unobservable from Dopplers, and with the simulator's own Q the filter grows
/// overconfident in it (velocity RMSE 0.48 m/s instead of 0.27 on this flight, measured).
fn estimator_config() -> RioConfig {
    let mut config = RioConfig { preprocess: radar::point_filter(), ..RioConfig::default() };
    config.radar.doppler_sigma_m_s = radar::DOPPLER_SIGMA;
    config.calibration.translation_sigma_m = 0.02;
    config.calibration.rotation_sigma_deg = 2.0;
    config
}

/// The same for the reference run on the scans with their elevations, with the Doppler
/// stage's per-point rows (the paper's eq. 7, each gated alone): the 3-D form of the
/// planar model.
fn reference_config(config: &RioConfig) -> RioConfig {
    let mut reference = config.clone();
    reference.updates.doppler_model = DopplerModel::PerPoint;
    reference
}

/// The estimator running `stages` over the flight, started at the first true pose and
/// velocity with zero biases (as after a rest): IMU samples pushed one by one, each scan
/// pushed once the IMU reaches its time.
fn run(sim: &Simulation, scans: &[RadarScan], config: &RioConfig, stages: Vec<Box<dyn ScanStage>>) -> Outcome<Run> {
    let (pose0, truth0) = (&sim.ground_truth[0], &sim.imu_truth[0]);
    let start = ImuState { p: pose0.position, q: pose0.orientation, v: truth0.velocity, ..ImuState::default() };
    let init = init_from_state(sim.imu[0].t, start, &InitSigmas::default());
    let mut estimator = RioEstimator::with_stages(config.clone(), &init, sim.imu[0], &sim.extrinsics, stages)?;
    let (mut reports, mut pending) = (Vec::new(), scans.iter().peekable());
    let (mut sq_vel, mut sq_pos, mut n) = (0.0, 0.0, 0usize);
    let (mut velocity_error, mut position_error) = (Vector3::zeros(), Vector3::zeros());
    for (k, sample) in sim.imu.iter().enumerate().skip(1) {
        while let Some(scan) = pending.next_if(|s| s.t <= sample.t) {
            estimator.push_scan(scan.clone());
        }
        reports.extend(estimator.push_imu(*sample)?);
        let est = estimator.imu_state();
        velocity_error = est.v - sim.imu_truth[k].velocity;
        position_error = est.p - sim.ground_truth[k].position;
        sq_vel += velocity_error.norm_squared();
        sq_pos += position_error.norm_squared();
        n += 1;
    }
    Ok(Run {
        estimator,
        scans: reports,
        velocity_rmse: (sq_vel / n as f64).sqrt(),
        position_rmse: (sq_pos / n as f64).sqrt(),
        final_velocity_error: velocity_error.norm(),
        final_position_error: position_error,
    })
}

fn print_errors(label: &str, run: &Run, flight_length: f64) {
    let drift = run.final_position_error.norm();
    println!(
        "  {label:<22}  {:>9.4} m/s  {:>14.4} m/s  {:>11.3} m  {:>16.3} m ({:.2} %)",
        run.velocity_rmse,
        run.final_velocity_error,
        run.position_rmse,
        drift,
        100.0 * drift / flight_length
    );
}

/// What the planar stage did, from the scans' reports and from the stage itself.
fn print_planar_stage(run: &Run, sim: &Simulation) {
    let (mut accepted, mut rejected, mut nis_sum, mut seconds, mut notes) = (0, 0, 0.0, 0.0, 0);
    for scan in &run.scans {
        let updates = scan.updates(NAME);
        accepted += updates.accepted;
        rejected += updates.rejected;
        nis_sum += scan.value("planar_doppler_nis").unwrap_or(0.0) * updates.accepted as f64;
        seconds += scan.stage(NAME).map_or(0.0, |s| s.seconds);
        notes += usize::from(scan.note(NAME).is_some());
    }
    println!("{NAME} run:");
    println!(
        "  Doppler points     {accepted} accepted, {rejected} rejected by the gate; {notes} scans without a point"
    );
    println!("  mean NIS           {:.3} per accepted point", nis_sum / accepted.max(1) as f64);
    println!("  stage time         {:.3} ms per scan", 1e3 * seconds / run.scans.len().max(1) as f64);
    if let Some(stage) = run.estimator.scan_stage::<PlanarDopplerStage>() {
        let totals = stage.totals();
        println!("  the stage's totals {} accepted, {} rejected", totals.accepted, totals.rejected);
    }
    let ext = run.estimator.extrinsics();
    let rotation = ext.rotation.angle_to(&sim.extrinsics.rotation).to_degrees();
    let translation = (ext.translation - sim.extrinsics.translation).norm();
    let d = run.final_position_error;
    println!("  final position err x {:.3}, y {:.3}, z {:.3} m", d.x, d.y, d.z);
    println!("  extrinsics error   {translation:.4} m, {rotation:.2} deg");
}

/// Why rio's 3-D Doppler stage did nothing with these scans: its notes.
fn print_doppler_stage(run: &Run) {
    let updated = run.scans.iter().filter(|s| s.updates("doppler").accepted > 0).count();
    let mut notes = std::collections::BTreeMap::<&str, usize>::new();
    for note in run.scans.iter().filter_map(|s| s.note("doppler")) {
        *notes.entry(note).or_default() += 1;
    }
    println!("doppler run (rio's 3-D stage on the planar scans): updated on {updated} of {} scans", run.scans.len());
    if let Some((note, count)) = notes.iter().max_by_key(|(_, count)| **count) {
        let others = notes.values().sum::<usize>() - count;
        println!("  its note on {count} scans: \"{note}\" (other notes on {others})");
    }
}
