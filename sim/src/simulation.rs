//! `simulate`: the flight, the IMU and the radar together, and the result's
//! truth, figures and writers.

use super::baro::simulate_baro;
use super::config::SimConfig;
use super::error::SimError;
use super::flat_trajectory::FlatTrajectory;
use super::imu::{simulate_imu, ImuTruth};
use super::radar::{PointTruth, RadarModel};
use super::rng::{item_seed, stream_seed, SimRng, Stream};
use super::scenario::{Flight, Scenario};
use super::world::World;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use sensors::io::{DatasetWriteOptions, DatasetWriter, McapWriter, Ros1BagWriter, RosWriteOptions, WriteError};
use sensors::trajectory::{sample_times, Trajectory};
use sensors::{BaroSample, Extrinsics, ImuSample, RadarScan, Record, StampedPose, Time};
use std::io::Write;
use std::path::Path;

/// The truth behind one radar scan (aligned with [`Simulation::scans`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ScanTruth {
    /// When the scan was measured (its stamp is this less `radar.time_offset_s`).
    pub t: Time,
    /// True radar velocity in the radar frame: R_IR^T (R_WI^T v_W + w x t_IR), m/s.
    pub radar_velocity: Vector3<f64>,
    /// True radar pose in the world (T_WR).
    pub world_from_radar: Isometry3<f64>,
    /// One per point of the scan, in order.
    pub points: Vec<PointTruth>,
    /// Scatterers in the field of view and range (and facing the radar).
    pub visible: usize,
    /// Detections before the cap on points per scan.
    pub detected: usize,
}

/// Figures of one simulation.
#[derive(Clone, Debug, PartialEq)]
pub struct SimStats {
    /// Recording length, s.
    pub duration_s: f64,
    /// Flown path length, m.
    pub flight_length_m: f64,
    pub scans_generated: usize,
    pub scans_dropped: usize,
    /// Scans with no detection: absent from [`Simulation::scans`] (a dataset cannot hold them).
    pub scans_empty: usize,
    pub points: usize,
    pub clutter_points: usize,
    pub points_per_scan_min: usize,
    pub points_per_scan_median: usize,
    pub points_per_scan_max: usize,
    pub scatterers: usize,
}

impl SimStats {
    /// Share of clutter among all written points.
    pub fn clutter_share(&self) -> f64 {
        self.clutter_points as f64 / self.points.max(1) as f64
    }
}

/// A simulated recording with its truth.
pub struct Simulation {
    pub config: SimConfig,
    /// Time stamp of the first sample (the flight's time 0).
    pub start: Time,
    pub world: World,
    /// The true radar-to-IMU extrinsics (as calibration.toml writes them).
    pub extrinsics: Extrinsics,
    pub trajectory: FlatTrajectory,
    pub imu: Vec<ImuSample>,
    /// Aligned with `imu`.
    pub imu_truth: Vec<ImuTruth>,
    /// IMU-frame poses at the IMU sample times.
    pub ground_truth: Vec<StampedPose>,
    /// Non-empty, not dropped scans, time-ordered.
    pub scans: Vec<RadarScan>,
    /// Aligned with `scans`.
    pub scan_truth: Vec<ScanTruth>,
    /// Barometer samples (empty with `[baro] enabled = false`).
    pub baro: Vec<BaroSample>,
    pub stats: SimStats,
}

/// Runs the simulation that `cfg` describes. Deterministic: the same config gives
/// bit-identical output.
pub fn simulate(cfg: &SimConfig) -> Result<Simulation, SimError> {
    cfg.validate()?;
    let flight: Flight = match cfg.scenario {
        Scenario::Mission => cfg.mission.flight(),
        Scenario::Random => cfg.random_flight.flight(stream_seed(cfg.seed, Stream::Flight)),
    }?;
    let start = Time::from_secs_f64(cfg.start_time_s);
    let world = World::generate(&cfg.world, stream_seed(cfg.seed, Stream::World));
    let m = &cfg.radar.mounting;
    let [qx, qy, qz, qw] = m.rotation_xyzw;
    let extrinsics = Extrinsics {
        translation: Vector3::from(m.translation_m),
        rotation: UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz)),
    };
    let imu = simulate_imu(
        &flight.trajectory,
        start,
        flight.duration_s,
        &cfg.effective_imu(),
        stream_seed(cfg.seed, Stream::Imu),
    );

    let baro = simulate_baro(
        &flight.trajectory,
        start,
        flight.duration_s,
        &cfg.effective_baro(),
        stream_seed(cfg.seed, Stream::Baro),
    );

    let radar_cfg = cfg.effective_radar();
    let model = RadarModel::new(&radar_cfg);
    let radar_seed = stream_seed(cfg.seed, Stream::Radar);
    let (mut scans, mut scan_truth) = (Vec::new(), Vec::new());
    let (mut generated, mut dropped, mut empty) = (0, 0, 0);
    for (k, (t, s)) in sample_times(start, radar_cfg.rate_hz, flight.duration_s).enumerate() {
        generated += 1;
        // One generator per scan: a drop never shifts the draws of later scans.
        let mut rng = SimRng::new(item_seed(radar_seed, k as u64));
        if rng.chance(radar_cfg.drop_probability) {
            dropped += 1;
            continue;
        }
        let kin = flight.trajectory.kinematics(s);
        let world_from_imu = Isometry3::from_parts(Translation3::from(kin.p), kin.q);
        let world_from_radar = world_from_imu * extrinsics.isometry();
        let v_imu = kin.q.inverse_transform_vector(&kin.v) + kin.w.cross(&extrinsics.translation);
        let radar_velocity = extrinsics.rotation.inverse_transform_vector(&v_imu);
        let out = model.scan(t, &world, &world_from_radar, &radar_velocity, &mut rng);
        if out.scan.points.is_empty() {
            empty += 1;
            continue;
        }
        scan_truth.push(ScanTruth {
            t,
            radar_velocity,
            world_from_radar,
            points: out.points,
            visible: out.visible,
            detected: out.detected,
        });
        let mut scan = out.scan;
        // Measured at t, stamped as the radar's clock has it.
        scan.t = Time(t.0 - (radar_cfg.time_offset_s * 1e9).round() as i64);
        scans.push(scan);
    }
    let mut counts: Vec<usize> = scans.iter().map(|s| s.points.len()).collect();
    counts.sort_unstable();
    let stats = SimStats {
        duration_s: flight.duration_s,
        flight_length_m: flight.trajectory.path_length(),
        scans_generated: generated,
        scans_dropped: dropped,
        scans_empty: empty,
        points: counts.iter().sum(),
        clutter_points: scan_truth.iter().flat_map(|s| &s.points).filter(|p| p.is_clutter()).count(),
        points_per_scan_min: counts.first().copied().unwrap_or(0),
        points_per_scan_median: counts.get(counts.len() / 2).copied().unwrap_or(0),
        points_per_scan_max: counts.last().copied().unwrap_or(0),
        scatterers: world.scatterers.len(),
    };
    Ok(Simulation {
        config: cfg.clone(),
        start,
        world,
        extrinsics,
        trajectory: flight.trajectory,
        imu: imu.samples,
        imu_truth: imu.truth,
        ground_truth: imu.poses,
        scans,
        scan_truth,
        baro,
        stats,
    })
}

/// Sort rank of a record at equal times, as the readers order them.
fn rank(r: &Record) -> u8 {
    match r {
        Record::Imu(_) => 0,
        Record::Radar(_) => 1,
        Record::GroundTruth(_) => 2,
        Record::Baro(_) => 3,
    }
}

impl Simulation {
    /// Every record in time order (IMU before radar before ground truth before barometer at
    /// equal times), as a reader of the written dataset yields them.
    pub fn records(&self) -> Vec<Record> {
        let mut out: Vec<Record> = Vec::with_capacity(self.imu.len() * 2 + self.scans.len() + self.baro.len());
        out.extend(self.imu.iter().map(|s| Record::Imu(*s)));
        out.extend(self.scans.iter().map(|s| Record::Radar(s.clone())));
        out.extend(self.ground_truth.iter().map(|p| Record::GroundTruth(*p)));
        out.extend(self.baro.iter().map(|b| Record::Baro(*b)));
        out.sort_by_key(|r| (r.time(), rank(r)));
        out
    }

    /// Writes the dataset directory of dataset-format.md (imu.csv, radar.csv with an
    /// intensity column, baro.csv, groundtruth.tum, calibration.toml), plus, for tests and
    /// reproduction only, sim_config.toml and radar_truth.csv (row-aligned with radar.csv:
    /// clutter flag, scatterer id or -1, noise-free x, y, z and unaliased Doppler).
    pub fn write_dataset(&self, dir: impl AsRef<Path>) -> Result<(), SimError> {
        let dir = dir.as_ref();
        let mut w = DatasetWriter::create(dir, &DatasetWriteOptions { intensity: true })?;
        for r in self.records() {
            w.write(&r)?;
        }
        w.write_extrinsics(&self.extrinsics)?;
        w.finish()?;
        let io = |name: &str, e: std::io::Error| SimError::Write(WriteError::new(dir.join(name), e));
        std::fs::write(dir.join("sim_config.toml"), self.config.to_toml_string())
            .map_err(|e| io("sim_config.toml", e))?;
        let truth_path = dir.join("radar_truth.csv");
        let file = std::fs::File::create(&truth_path).map_err(|e| io("radar_truth.csv", e))?;
        let mut f = std::io::BufWriter::new(file);
        let mut write_truth = || -> std::io::Result<()> {
            writeln!(f, "t,is_clutter,scatterer_id,x,y,z,doppler")?;
            for s in &self.scan_truth {
                for p in &s.points {
                    let id = p.scatterer.map_or(-1, i64::from);
                    let q = p.position;
                    writeln!(
                        f,
                        "{},{},{},{:?},{:?},{:?},{:?}",
                        s.t,
                        u8::from(p.is_clutter()),
                        id,
                        q.x,
                        q.y,
                        q.z,
                        p.doppler
                    )?;
                }
            }
            f.flush()
        };
        write_truth().map_err(|e| io("radar_truth.csv", e))
    }

    /// Writes a ROS 1 bag (sensor_msgs/Imu, PointCloud2, PoseStamped, FluidPressure).
    pub fn write_bag(&self, path: impl AsRef<Path>, opts: &RosWriteOptions) -> Result<(), SimError> {
        let mut w = Ros1BagWriter::create(path, opts)?;
        for r in self.records() {
            w.write(&r)?;
        }
        Ok(w.finish()?)
    }

    /// Writes a ROS 2 MCAP file (CDR messages).
    pub fn write_mcap(&self, path: impl AsRef<Path>, opts: &RosWriteOptions) -> Result<(), SimError> {
        let mut w = McapWriter::create(path, opts)?;
        for r in self.records() {
            w.write(&r)?;
        }
        Ok(w.finish()?)
    }
}
