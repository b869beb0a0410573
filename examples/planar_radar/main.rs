//! A second radar kind end to end: an automotive-style radar that measures range,
//! azimuth and Doppler but no elevation (every point has z = 0 in its frame). The
//! filter is the IMU process model plus one new measurement model, the planar Doppler
//! (planar_doppler.rs); the data come from the project's simulator (radar.rs).
//! docs/plugin-radar.md walks through it.
//!
//!     cargo run --release --example planar_radar
//!
//! No RANSAC: rio's 3-point RANSAC needs directions that span 3D, and planar
//! directions are coplanar (every sample is degenerate). Per-point chi-squared gating
//! rejects clutter instead, which works because the IMU keeps the predicted velocity
//! within a few cm/s between scans.
//!
//! What the Dopplers cannot see: position and yaw (as with any Doppler-only RIO), and
//! the velocity along the radar plane's normal at each instant. Mounted level, that
//! normal is always vertical and the vertical velocity is never observed; pitched 45°
//! (the paper's mounting, kept here) the normal turns with the yaw, so over a flight
//! every direction is seen.

mod planar_doppler;
mod radar;

use eskf::Filter;
use planar_doppler::PlanarDoppler;
use rio::models::{Calibration, RadarExtrinsics};
use rio::preprocess::filter_points;
use rio_cli::sim::simulate;
use sensors::imu::{init_from_state, ImuBlocks, ImuInterval, ImuProcessModel, ImuState, InitSigmas};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sim = simulate(&radar::sim_config(1))?;
    let scans: Vec<_> = sim.scans.iter().map(radar::project_to_plane).collect();

    // Start from the first true pose and velocity with zero biases, as after a rest.
    let (pose0, truth0) = (&sim.ground_truth[0], &sim.imu_truth[0]);
    let start = ImuState { p: pose0.position, q: pose0.orientation, v: truth0.velocity, ..ImuState::default() };
    let mut filter = Filter::new();
    let imu = ImuBlocks::add_to(&mut filter, &init_from_state(sim.imu[0].t, start, &InitSigmas::default()))?;
    let calibration = Calibration::Estimated { translation_sigma: 0.02, rotation_sigma: 2f64.to_radians() };
    let extrinsics = RadarExtrinsics::add_to(&mut filter, &sim.extrinsics, calibration)?;
    // The estimator's process noise (rio's drone IMU, ~10x the simulated one): yaw is
    // unobservable from Dopplers, and with the simulator's own Q the filter grows
    // overconfident in it (velocity RMSE 0.46 m/s instead of 0.27, measured).
    let process = ImuProcessModel::new(imu, rio::config::drone_imu_noise());
    let beam = radar::BEAM_HALF_ELEVATION_DEG.to_radians();
    let fov = radar::point_filter();

    let (mut sq_vel, mut sq_pos, mut n) = (0.0, 0.0, 0usize);
    let (mut accepted, mut rejected) = (0usize, 0usize);
    let mut pending = scans.iter().peekable();
    for (k, pair) in sim.imu.windows(2).enumerate() {
        filter.propagate(&process, &ImuInterval { from: pair[0], to: pair[1] })?;
        // Scans are on IMU sample times (radar.rs); the reading at the scan is ω̃.
        while let Some(scan) = pending.next_if(|s| s.t <= pair[1].t) {
            let points = filter_points(&scan.points, &fov).points;
            if points.is_empty() {
                continue;
            }
            let model = PlanarDoppler::new(&imu, extrinsics, pair[1].gyro, &points, radar::DOPPLER_SIGMA, beam)?;
            let report = filter.update(&model)?;
            accepted += report.accepted_groups();
            rejected += report.rejected_groups();
        }
        let est = imu.read(filter.state())?;
        sq_vel += (est.v - sim.imu_truth[k + 1].velocity).norm_squared();
        sq_pos += (est.p - sim.ground_truth[k + 1].position).norm_squared();
        n += 1;
    }

    let est = imu.read(filter.state())?;
    let (end, end_v) = (sim.ground_truth[n].position, sim.imu_truth[n].velocity);
    let ext = extrinsics.read(filter.state())?;
    let clutter = sim.stats.clutter_share() * 100.0;
    println!(
        "IMU + planar radar (no elevation, beam ±{} deg), {:.1} s, {:.1} m flown, {} scans, {} points ({clutter:.0} % clutter)",
        radar::BEAM_HALF_ELEVATION_DEG,
        sim.stats.duration_s,
        sim.stats.flight_length_m,
        scans.len(),
        sim.stats.points
    );
    println!("  Doppler points     {accepted} accepted, {rejected} rejected by the gate");
    println!("  velocity RMSE      {:.4} m/s", (sq_vel / n as f64).sqrt());
    println!("  final velocity err {:.4} m/s", (est.v - end_v).norm());
    println!("  position RMSE      {:.3} m", (sq_pos / n as f64).sqrt());
    let drift = est.p - end;
    println!(
        "  final position err {:.3} m ({:.2} % of distance; x {:.3}, y {:.3}, z {:.3})",
        drift.norm(),
        100.0 * drift.norm() / sim.stats.flight_length_m,
        drift.x,
        drift.y,
        drift.z
    );
    let ext_rot = ext.rotation.angle_to(&sim.extrinsics.rotation).to_degrees();
    println!("  extrinsics error   {:.4} m, {ext_rot:.2} deg", (ext.translation - sim.extrinsics.translation).norm());
    filter.covariance().check()?;
    Ok(())
}
