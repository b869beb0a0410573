//! The command line (clap derive). docs/cli.md describes every option; scripts rely on
//! the names, so change them only with care.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Where `rio` and `rio run` write their output folder by default.
pub const DEFAULT_OUT: &str = "rio-output";

const EXAMPLES: &str = "\
Examples:
  rio                                   simulate the built-in mission, run, write rio-output/
  rio simulate --out flight --bag --mcap
  rio run flight --out flight-run       run a dataset directory
  rio run flight/recording.bag --imu-topic /imu --radar-topic /ti_mmwave/radar_scan_pcl
  rio run flight --ablation doppler-only --start ground-truth

Exit codes: 0 success, 2 bad input or usage, 1 internal failure. See docs/cli.md.";

/// rio: radar-inertial odometry (Michalczyk et al. 2023) in Rust.
///
/// With no subcommand: simulate the built-in mission (a drone flying a closed loop twice in
/// a room, TI AWR1843-like radar at 15 Hz, 200 Hz IMU), run the estimator on it, print the
/// summary and write the output folder (default rio-output/). The estimator runs on its
/// defaults, told only the radar's Doppler aliasing limit, as a user who does not know
/// their sensors' noise would run it (`rio run --matched-noise`: told the simulator's noise).
#[derive(Debug, Parser)]
#[command(name = "rio", version, after_help = EXAMPLES, args_conflicts_with_subcommands = true)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,

    /// Seed of the simulated world and sensor noise (built-in mission only).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,

    /// Output folder (created if missing; files in it are overwritten).
    #[arg(long, value_name = "DIR", default_value = DEFAULT_OUT)]
    pub out: PathBuf,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run the estimator on a recording (or the built-in simulated flight) and write the output folder.
    #[command(after_help = RUN_EXAMPLES)]
    Run(RunArgs),
    /// Simulate a flight and write it as a dataset directory (optionally also a ROS 1 bag and an MCAP).
    #[command(after_help = SIMULATE_EXAMPLES)]
    Simulate(SimulateArgs),
    /// Compare an estimated trajectory with ground truth (both TUM files): APE without and
    /// with SE(3)/4-DoF alignment, MAE, final drift, RPE (docs/evaluation.md).
    #[command(after_help = EVAL_EXAMPLES)]
    Eval(EvalArgs),
    /// Many seeded simulated runs in parallel: mean and spread of the metrics, the NEES
    /// consistency test over the runs, optionally the ablations side by side (docs/montecarlo.md).
    #[command(after_help = MONTECARLO_EXAMPLES)]
    Montecarlo(MontecarloArgs),
    /// Closed-loop flight: a simulated quadrotor flies the mission (take-off, the pattern
    /// twice, landing) with the estimator as its only observer, under radar drops, bursts,
    /// IMU jitter and delays; prints the paper's table I and writes plots (docs/fly.md).
    #[command(after_help = super::fly::FLY_EXAMPLES)]
    Fly(super::fly::FlyArgs),
    /// Fly it without ROS: the TI radar's UART and the autopilot's MAVLink IMU in, the
    /// estimate out as MAVLink ODOMETRY, a status line once a second, the output folder at
    /// the stop (docs/live.md).
    #[command(after_help = super::live::LIVE_EXAMPLES)]
    Live(super::live::LiveArgs),
}

/// Where `rio montecarlo` writes by default.
pub const DEFAULT_MONTECARLO_OUT: &str = "rio-montecarlo";

const MONTECARLO_EXAMPLES: &str = "\
Examples:
  rio montecarlo                                20 runs of the mission, seeds 1..=20
  rio montecarlo --runs 50 --ablations --jobs 2
  rio montecarlo --runs 3 --config short.toml   e.g. scenario = \"random\", [random_flight] flight_s = 10
  rio montecarlo --noise-scale 0.5,1,2,3        the same seeds with the sensors 0.5 to 3 times as noisy
  rio montecarlo --noise-scale 1,2 --calibration-offset 0.4,20   does online calibration converge?
  rio montecarlo --calibration-offset 0.2,10 --configured-calibration-prior   ...when nobody said it was off?
  rio montecarlo --matched-noise                the consistency reference: the estimator told the noise

The estimator runs on its defaults (RioConfig::default(), or --estimator-config), told only
the simulated radar's Doppler aliasing limit, as a user who does not know their sensors'
noise would run it; --matched-noise gives it the simulator's noise levels instead.";

/// Options of `rio montecarlo`.
#[derive(Debug, Args)]
pub struct MontecarloArgs {
    /// Number of simulated runs (seeds SEED-START, SEED-START + 1, ...).
    #[arg(long, value_name = "N", default_value_t = 20, value_parser = clap::value_parser!(u64).range(1..=100_000))]
    pub runs: u64,
    /// Seed of the first run.
    #[arg(long, value_name = "S", default_value_t = 1)]
    pub seed_start: u64,
    /// Which flight. Default: the config's, else mission.
    #[arg(long, value_enum, value_name = "NAME")]
    pub scenario: Option<ScenarioArg>,
    /// Also run the ablations doppler-only, no-landmarks and fixed-calibration on every seed
    /// and compare them with the full estimator.
    #[arg(long)]
    pub ablations: bool,
    /// Simulator settings, a TOML file of SimConfig (as `rio simulate --config`; its seed is
    /// replaced by each run's).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Estimator settings, a TOML file of rio::RioConfig (as `rio run --config`); each
    /// variant applies its ablation to them. Default: the built-in settings
    /// (RioConfig::default()). Either way the estimator is told the simulated radar's Doppler
    /// aliasing limit unless the file sets one.
    #[arg(long, value_name = "FILE")]
    pub estimator_config: Option<PathBuf>,
    /// Give the estimator the simulated sensors' noise (IMU densities and bias random walks,
    /// radar range, angle and Doppler sigmas, of every scale) in place of its own: the
    /// consistency reference, not what a user gets.
    #[arg(long)]
    pub matched_noise: bool,
    /// Sensor-noise sweep: run every seed once per scale, with the simulated IMU's
    /// white-noise densities and bias random walks and the radar's range, azimuth,
    /// elevation and Doppler sigmas times the scale (the estimator keeps its settings);
    /// adds the per-scale table and montecarlo_noise_scale.svg/.png. Default: 1.
    #[arg(long, value_name = "S1,S2,...", value_delimiter = ',', value_parser = parse_noise_scale)]
    pub noise_scale: Vec<f64>,
    /// Start every run's extrinsics M metres and DEG degrees per axis off the truth (as
    /// rio/tests/integration/calibration_convergence.rs: translation minus (M, M, M), rotation by Euler
    /// angles (DEG, DEG, DEG)), the calibration prior loosened to σ = M and DEG (unless
    /// --configured-calibration-prior).
    /// Default: start at the true extrinsics.
    #[arg(long, value_name = "M,DEG", value_parser = parse_calibration_offset)]
    pub calibration_offset: Option<rio_batch::montecarlo::CalibrationOffset>,
    /// With --calibration-offset: keep the configured calibration prior instead of loosening
    /// it, as for a user who does not know their calibration.toml is off (a run whose
    /// calibration moves beyond the prior is repeated from the calibration it learnt).
    #[arg(long, requires = "calibration_offset")]
    pub configured_calibration_prior: bool,
    /// Output folder for montecarlo.json, montecarlo_nees.csv and the plots.
    #[arg(long, value_name = "DIR", default_value = DEFAULT_MONTECARLO_OUT)]
    pub out: PathBuf,
    /// Parallel runs. Default: one per core.
    #[arg(long, value_name = "J", value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub jobs: Option<u64>,
}

const EVAL_EXAMPLES: &str = "\
Examples:
  rio eval rio-output/trajectory.tum rio-output/groundtruth.tum
  rio eval est.tum gt.tum --json | jq .ate_rmse_se3_m";

/// Options of `rio eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// The estimated trajectory (TUM: t x y z qx qy qz qw).
    #[arg(value_name = "EST")]
    pub estimate: PathBuf,
    /// The ground truth (TUM).
    #[arg(value_name = "GT")]
    pub ground_truth: PathBuf,
    /// Print one JSON object with the metrics.json keys instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Largest time difference of an associated pose pair, seconds (like evo's --t_max_diff).
    #[arg(long, default_value_t = 0.01, value_name = "S")]
    pub max_time_diff: f64,
}

const RUN_EXAMPLES: &str = "\
Examples:
  rio run                                   the built-in simulated mission
  rio run flight --out flight-run           a dataset directory (imu.csv, radar.csv, ...)
  rio run flight.mcap --calibration calib.toml --radar-stamp trigger
  rio run flight.bag --ablation fixed-calibration --start ground-truth
  rio run flight --mavlink udp:127.0.0.1:14580   stream the estimate to PX4 SITL as MAVLink ODOMETRY";

const SIMULATE_EXAMPLES: &str = "\
Examples:
  rio simulate --out flight                     the built-in mission, seed 1
  rio simulate --out r7 --scenario random --seed 7 --bag --mcap
  rio simulate --out short --config short.toml  e.g. scenario = \"random\", [random_flight] flight_s = 10";

/// Options of `rio run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// A dataset directory, a ROS 1 bag (.bag), a ROS 2 MCAP file (.mcap) or a ROS 2 bag
    /// directory (metadata.yaml and .mcap files). Without it: the built-in simulated mission
    /// (see --seed).
    #[arg(value_name = "INPUT")]
    pub input: Option<PathBuf>,

    /// Estimator settings, a TOML file of rio::RioConfig (every key optional; unknown keys are
    /// errors). Default: the built-in settings (docs/rio.md). On simulated data (the built-in
    /// flight, or a dataset with the sim_config.toml of `rio simulate`) the estimator is also
    /// told the radar's Doppler aliasing limit, unless the file sets one.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// On simulated data (as above), give the estimator the simulated sensors' noise levels
    /// in place of its own: the consistency reference, not what a user gets. An error for a
    /// recording without sim_config.toml.
    #[arg(long)]
    pub matched_noise: bool,

    /// Output folder (created if missing; files in it are overwritten).
    #[arg(long, value_name = "DIR", default_value = DEFAULT_OUT)]
    pub out: PathBuf,

    /// Initial radar-to-IMU extrinsics, a calibration.toml. Default: the recording's
    /// calibration.toml (in the dataset or ROS 2 bag directory, or beside the recording).
    /// Where the run moves them beyond their prior ([calibration] in --config), the recording
    /// runs again from the calibration learnt, and the summary says so.
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<PathBuf>,

    /// Variant of the estimator: full, or one of the paper's ablations.
    #[arg(long, value_enum, default_value_t = AblationArg::Full)]
    pub ablation: AblationArg,

    /// How the filter starts: `rest` estimates tilt and biases from the rest before take-off
    /// (position and yaw from the first ground-truth pose if any, else zero); `ground-truth`
    /// starts at the first ground-truth pose with zero biases.
    #[arg(long, value_enum, default_value_t = StartArg::Rest)]
    pub start: StartArg,

    /// Seed of the built-in simulated mission (only without INPUT).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,

    #[command(flatten)]
    pub ros: RosArgs,

    #[command(flatten)]
    pub mavlink: MavlinkArgs,
}

/// Streaming the estimate to a flight controller (docs/flight-stack.md).
#[derive(Debug, Args, Default)]
#[command(next_help_heading = "MAVLink bridge (to PX4 / ArduPilot)")]
pub struct MavlinkArgs {
    /// Send the estimate as MAVLink 2 ODOMETRY (and a 1 Hz HEARTBEAT) over UDP while the run
    /// goes, e.g. udp:127.0.0.1:14580 (PX4 SITL's onboard link).
    #[arg(long, value_name = "udp:HOST:PORT", value_parser = parse_endpoint)]
    pub mavlink: Option<rio_mavlink::Endpoint>,

    /// `realtime`: send at the recording's speed (the run waits); `fast`: as fast as the run goes.
    #[arg(long, value_enum, value_name = "PACE", default_value_t = PaceArg::Realtime, requires = "mavlink")]
    pub mavlink_pace: PaceArg,

    /// Most ODOMETRY messages per second of recording time (at most one per IMU sample).
    #[arg(long, value_name = "HZ", default_value_t = rio_mavlink::bridge::DEFAULT_RATE_HZ,
          value_parser = parse_rate, requires = "mavlink")]
    pub mavlink_rate: f64,

    /// The pose's frame_id: `local-frd` (heading arbitrary; ArduPilot needs it, PX4 takes it) or
    /// `local-ned` (only if the world's y axis points north). The numbers are the same.
    #[arg(long, value_enum, value_name = "FRAME", default_value_t = MavFrameArg::LocalFrd, requires = "mavlink")]
    pub mavlink_frame: MavFrameArg,

    /// MAVLink system id of the messages: the vehicle's (usually 1).
    #[arg(long, value_name = "ID", default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..), requires = "mavlink")]
    pub mavlink_sysid: u8,
}

fn parse_noise_scale(s: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| format!("'{s}' is not a number"))?;
    rio_sim::check_noise_scale(x).map_err(|e| e.to_string())
}

fn parse_calibration_offset(s: &str) -> Result<rio_batch::montecarlo::CalibrationOffset, String> {
    s.parse().map_err(|e: rio_batch::montecarlo::BadCalibrationOffset| e.to_string())
}

fn parse_endpoint(s: &str) -> Result<rio_mavlink::Endpoint, String> {
    s.parse().map_err(|e: rio_mavlink::EndpointError| e.to_string())
}

fn parse_rate(s: &str) -> Result<f64, String> {
    let max = rio_mavlink::bridge::MAX_RATE_HZ;
    match s.parse::<f64>() {
        Ok(r) if r.is_finite() && r > 0.0 && r <= max => Ok(r),
        _ => Err(format!("'{s}' is not a rate in Hz in (0, {max}]")),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum PaceArg {
    /// At the recording's speed.
    #[default]
    Realtime,
    /// As fast as the estimator runs.
    Fast,
}

impl From<PaceArg> for rio_mavlink::Pace {
    fn from(p: PaceArg) -> Self {
        match p {
            PaceArg::Realtime => rio_mavlink::Pace::Realtime,
            PaceArg::Fast => rio_mavlink::Pace::Fast,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Default)]
pub enum MavFrameArg {
    /// MAV_FRAME_LOCAL_FRD (20).
    #[default]
    LocalFrd,
    /// MAV_FRAME_LOCAL_NED (1).
    LocalNed,
}

impl From<MavFrameArg> for rio_mavlink::MavFrameChoice {
    fn from(f: MavFrameArg) -> Self {
        match f {
            MavFrameArg::LocalFrd => rio_mavlink::MavFrameChoice::LocalFrd,
            MavFrameArg::LocalNed => rio_mavlink::MavFrameChoice::LocalNed,
        }
    }
}

/// Options for .bag, .mcap and ROS 2 bag inputs (ignored for a dataset directory).
#[derive(Debug, Args)]
#[command(next_help_heading = "Recording options (.bag / .mcap / ROS 2 bag directory)")]
pub struct RosArgs {
    /// sensor_msgs/Imu topic. Default: the only topic of that type.
    #[arg(long, value_name = "TOPIC")]
    pub imu_topic: Option<String>,

    /// sensor_msgs/PointCloud2 radar topic. Default: the only topic of that type.
    #[arg(long, value_name = "TOPIC")]
    pub radar_topic: Option<String>,

    /// geometry_msgs/PoseStamped ground-truth topic. Default: the only topic of that type, if any.
    #[arg(long, value_name = "TOPIC")]
    pub ground_truth_topic: Option<String>,

    /// std_msgs/Header topic whose stamps time the scans. Default: the only topic of that type, if any.
    #[arg(long, value_name = "TOPIC")]
    pub trigger_topic: Option<String>,

    /// PointCloud2 field holding the Doppler velocity, m/s. Default: tries velocity, doppler, v_doppler.
    #[arg(long, value_name = "NAME")]
    pub doppler_field: Option<String>,

    /// Where scan times come from: the header stamp, the record (log) time, or the trigger
    /// topic; `auto` takes the header unless it is zero, then the trigger topic, else record time.
    #[arg(long, value_enum, default_value_t = RadarStampArg::Auto)]
    pub radar_stamp: RadarStampArg,

    /// Which trigger a trigger-timed cloud belongs to: the latest before it, or the one before
    /// that (ti_mmwave_rospkg publishes a frame once the next has begun); `auto` takes the
    /// previous one when the clouds' header stamps are zero, else the latest.
    #[arg(long, value_enum, value_name = "WHICH", default_value_t = TriggerFrameArg::Auto)]
    pub trigger_frame: TriggerFrameArg,

    /// Added to the trigger's stamp to time a scan, ms: e.g. half the radar's chirp frame
    /// length to time it at the middle of its frame. Without it (0), a trigger-timed
    /// recording has its radar time offset estimated instead (`[time_offset]
    /// estimate_when_trigger_timed`, docs/rio.md).
    #[arg(long, value_name = "MS", default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_frame_offset)]
    pub radar_frame_offset_ms: f64,

    /// sensor_msgs/FluidPressure barometer topic. Default: found automatically (the only topic
    /// of that type, if there is exactly one; else none is read).
    #[arg(long, value_name = "TOPIC")]
    pub baro_topic: Option<String>,
}

fn parse_frame_offset(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x.abs() <= 1000.0 => Ok(x),
        _ => Err(format!("'{s}' is not a time in ms within +-1000")),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TriggerFrameArg {
    Auto,
    Latest,
    Previous,
}

impl From<TriggerFrameArg> for sensors::io::TriggerFrame {
    fn from(s: TriggerFrameArg) -> Self {
        use sensors::io::TriggerFrame;
        match s {
            TriggerFrameArg::Auto => TriggerFrame::Auto,
            TriggerFrameArg::Latest => TriggerFrame::Latest,
            TriggerFrameArg::Previous => TriggerFrame::Previous,
        }
    }
}

/// Options of `rio simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// Output dataset directory: imu.csv, radar.csv, groundtruth.tum, calibration.toml,
    /// sim_config.toml, radar_truth.csv (created if missing; files in it are overwritten).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,

    /// Seed of the world, flight and sensor noise. Default: the config's, else 1.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,

    /// Which flight. Default: the config's, else mission.
    #[arg(long, value_enum, value_name = "NAME")]
    pub scenario: Option<ScenarioArg>,

    /// Simulator settings, a TOML file of SimConfig (every key optional; docs/simulator.md).
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,

    /// Also write the same data as a ROS 1 bag, DIR/recording.bag.
    #[arg(long)]
    pub bag: bool,

    /// Also write the same data as a ROS 2 MCAP file, DIR/recording.mcap.
    #[arg(long)]
    pub mcap: bool,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum AblationArg {
    /// All updates and online calibration.
    Full,
    /// Doppler velocity updates only.
    DopplerOnly,
    /// No persistent landmarks.
    NoLandmarks,
    /// No trail (past-point distance) updates.
    NoTrails,
    /// Extrinsics fixed at their initial value.
    FixedCalibration,
    /// The barometer (when the recording has one) not fused.
    NoBarometer,
}

impl From<AblationArg> for rio::Ablation {
    fn from(a: AblationArg) -> Self {
        match a {
            AblationArg::Full => rio::Ablation::Full,
            AblationArg::DopplerOnly => rio::Ablation::DopplerOnly,
            AblationArg::NoLandmarks => rio::Ablation::NoLandmarks,
            AblationArg::NoTrails => rio::Ablation::NoTrails,
            AblationArg::FixedCalibration => rio::Ablation::FixedCalibration,
            AblationArg::NoBarometer => rio::Ablation::NoBarometer,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// From the rest period at the start of the recording.
    Rest,
    /// From the first ground-truth pose.
    GroundTruth,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RadarStampArg {
    Auto,
    Header,
    RecordTime,
    Trigger,
}

impl From<RadarStampArg> for sensors::io::StampSource {
    fn from(s: RadarStampArg) -> Self {
        use sensors::io::StampSource;
        match s {
            RadarStampArg::Auto => StampSource::Auto,
            RadarStampArg::Header => StampSource::Header,
            RadarStampArg::RecordTime => StampSource::RecordTime,
            RadarStampArg::Trigger => StampSource::Trigger,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ScenarioArg {
    /// The built-in closed-loop mission.
    Mission,
    /// A random smooth flight from the seed.
    Random,
}

impl From<ScenarioArg> for rio_sim::Scenario {
    fn from(s: ScenarioArg) -> Self {
        match s {
            ScenarioArg::Mission => rio_sim::Scenario::Mission,
            ScenarioArg::Random => rio_sim::Scenario::Random,
        }
    }
}

impl RunArgs {
    /// `rio run` on the built-in mission with `seed`, writing to `out`, everything else default.
    pub fn builtin(seed: u64, out: PathBuf) -> Self {
        RunArgs {
            input: None,
            config: None,
            matched_noise: false,
            out,
            calibration: None,
            ablation: AblationArg::Full,
            start: StartArg::Rest,
            seed,
            ros: RosArgs {
                imu_topic: None,
                radar_topic: None,
                ground_truth_topic: None,
                trigger_topic: None,
                doppler_field: None,
                radar_stamp: RadarStampArg::Auto,
                trigger_frame: TriggerFrameArg::Auto,
                radar_frame_offset_ms: 0.0,
                baro_topic: None,
            },
            mavlink: MavlinkArgs {
                mavlink_rate: rio_mavlink::bridge::DEFAULT_RATE_HZ,
                mavlink_sysid: 1,
                ..MavlinkArgs::default()
            },
        }
    }
}
