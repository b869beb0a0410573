//! `rio run` (and `rio` with no arguments): get the records (simulate the built-in flight or
//! read a recording), run the estimator, print the summary and write the output folder.

use super::args::{MavlinkArgs, RunArgs};
use super::error::{CliError, CliResult};
use super::output::{create_dir, write_outputs, GroundTruth};
use super::progress;
use super::reports::{write_reports, ReportInputs};
use super::summary::{summary, SummaryInput};
use rio::RioConfig;
use rio_batch::run::{run_with_hooks, Start};
use rio_batch::EstimatorNoise;
use rio_mavlink::{Bridge, BridgeConfig, GyroCursor, UdpSink};
use rio_sim::{simulate, SimConfig};
use sensors::io::{is_ros2_bag, open_recording, read_calibration, RosReadOptions};
use sensors::{Extrinsics, Record, StampedPose};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The calibration file looked for in a dataset or ROS 2 bag directory, or beside a recording.
const RECORDING_CALIBRATION: &str = "calibration.toml";
/// Written by `rio simulate`; gives the simulated radar's Doppler aliasing limit (and the
/// sensors' noise, for `--matched-noise`).
const SIM_CONFIG: &str = "sim_config.toml";
const DATASET_GROUND_TRUTH: &str = "groundtruth.tum";

/// The records of a run and what is known about them.
struct Input {
    records: Vec<Record>,
    truth: Vec<StampedPose>,
    /// Where groundtruth.tum of the output comes from: a file to copy, else `truth`.
    truth_file: Option<PathBuf>,
    initial_extrinsics: Extrinsics,
    true_extrinsics: Option<Extrinsics>,
    source: String,
    prepare: (&'static str, f64),
    read_warnings: Vec<String>,
    /// The radar scans are timed by a hardware trigger (the start of their frame).
    trigger_timed: bool,
    /// The simulator's settings, where the data is simulated here.
    sim: Option<SimConfig>,
}

/// Runs `rio run` with `args`.
pub fn run_command(args: &RunArgs) -> CliResult<()> {
    let mut config = match &args.config {
        Some(path) => load_config(path)?,
        None => RioConfig::default(),
    };
    config = config.ablation(args.ablation.into());
    let input = match &args.input {
        None => simulated(args)?,
        Some(path) => recording(path, args)?,
    };
    let where_ = args.input.as_ref().map_or_else(|| "the simulated flight".to_string(), |p| p.display().to_string());
    let noise = EstimatorNoise::matched_if(args.matched_noise);
    match &input.sim {
        // As a user runs it: the estimator's own noise settings, told the radar's aliasing
        // limit; the simulator's noise only on request (batch/src/estimator_noise.rs).
        Some(sim) => config = noise.apply(sim, config),
        None if args.matched_noise => {
            return Err(CliError::input(format!(
                "{where_}: --matched-noise needs the simulator's settings, and the recording has no {SIM_CONFIG}"
            )))
        }
        None => {}
    }
    let estimator_noise = estimator_noise_line(input.sim.as_ref().map(|_| noise), args.config.as_deref());
    let time_offset = if config.time_offset.estimate {
        Some("estimated")
    } else if input.trigger_timed && config.time_offset.trigger_timed(args.ros.radar_frame_offset_ms != 0.0) {
        Some("estimated: the scans are timed by a trigger, the start of their frame")
    } else {
        None
    };
    let imu_samples = input.records.iter().filter(|r| matches!(r, Record::Imu(_))).count();
    let scans = input.records.iter().filter(|r| matches!(r, Record::Radar(_))).count();
    if imu_samples == 0 {
        return Err(CliError::input(format!("{where_}: the recording has no IMU samples")));
    }
    let start = match args.start {
        super::args::StartArg::Rest => Start::Rest { reference: input.truth.first().copied() },
        super::args::StartArg::GroundTruth => match input.truth.first() {
            Some(p) => Start::Pose(*p),
            None => {
                return Err(CliError::input(format!(
                    "{where_}: --start ground-truth needs ground truth, and the recording has none"
                )))
            }
        },
    };
    // Before anything is written, so a bad endpoint leaves no output folder behind.
    let mut bridge = match &args.mavlink.mavlink {
        Some(endpoint) => Some(open_bridge(endpoint, &args.mavlink)?),
        None => None,
    };
    if bridge.is_some() {
        // The estimates stream as the run goes: a second run would stream the flight again.
        config.calibration.max_reruns = 0;
    }
    create_dir(&args.out)?;

    let mut gyro = GyroCursor::new(&input.records);
    let bar = progress::bar("running ", input.records.len() as u64);
    let result = run_with_hooks(
        &input.records,
        &config,
        &input.initial_extrinsics,
        start,
        &mut |done| {
            if done == 0 && bar.position() > 0 {
                // A run again from the calibration the first one learnt (rio_batch::rerun).
                bar.set_message("running again from the calibration learnt ");
                bar.reset_eta();
            }
            bar.set_position(done as u64)
        },
        &mut |e| {
            if let Some(b) = bridge.as_mut() {
                b.on_estimate(e, gyro.gyro_at(e.t));
            }
        },
    );
    bar.finish_and_clear();
    let out = result.map_err(|e| match e.is_bad_input() {
        true => CliError::input(format!("{where_}: {e} (try --start ground-truth)")),
        false => CliError::internal(e),
    })?;

    let duration_s = match (input.records.first(), input.records.last()) {
        (Some(a), Some(b)) => b.time().seconds_since(a.time()),
        _ => 0.0,
    };
    let text = summary(&SummaryInput {
        source: input.source,
        duration_s,
        scans,
        imu_samples,
        truth: &input.truth,
        true_extrinsics: input.true_extrinsics,
        initial_extrinsics: input.initial_extrinsics,
        prepare: input.prepare,
        read_warnings: input.read_warnings,
        time_offset,
        estimator_noise,
        radar: &config.radar,
        out: &out,
    });
    let ground_truth = match input.truth_file {
        Some(f) => Some(GroundTruth::File(f)),
        None => Some(GroundTruth::Poses(&input.truth)),
    };
    // The data files on a thread of their own, beside the plots and the report: they share
    // nothing but the run's output, read-only.
    let writing = Instant::now();
    let (files, reports) = std::thread::scope(|scope| {
        let files = scope.spawn(|| write_outputs(&args.out, &out, ground_truth).map(|()| writing.elapsed()));
        let reports = (|| {
            let metrics = match input.truth.len() >= 3 {
                true => Some(super::eval::run_metrics(&out, &input.truth, input.true_extrinsics, duration_s)?),
                false => None,
            };
            let plots =
                rio_report::PlotInputs { run: &out, truth: &input.truth, true_extrinsics: input.true_extrinsics };
            write_reports(&args.out, &ReportInputs { summary: &text, metrics: metrics.as_ref(), plots: Some(plots) })
        })()
        .map(|()| writing.elapsed());
        (files.join().unwrap_or_else(|panic| std::panic::resume_unwind(panic)), reports)
    });
    let (files_s, reports_s) = (files?.as_secs_f64(), reports?.as_secs_f64());
    let written = format!(
        "written in {:.2} s: data files {files_s:.2} s, beside them plots and report {reports_s:.2} s",
        files_s.max(reports_s)
    );
    let mavlink = bridge.map(|b| mavlink_line(&b, &args.mavlink)).unwrap_or_default();
    super::print_stdout(&format!("{text}\n{mavlink}output: {} ({written})\n", args.out.display()));
    Ok(())
}

/// What the summary says about the estimator's noise model.
fn estimator_noise_line(simulated: Option<EstimatorNoise>, config: Option<&Path>) -> String {
    let settings = config.map_or_else(|| "RioConfig::default()".to_string(), |p| p.display().to_string());
    match simulated {
        Some(EstimatorNoise::Defaults) => format!("defaults ({settings}, told the radar's Doppler limit)"),
        Some(EstimatorNoise::Matched) => {
            format!("matched to the simulator ({settings} with the simulated sensors' noise: a consistency reference)")
        }
        None => settings,
    }
}

fn open_bridge(endpoint: &rio_mavlink::Endpoint, args: &MavlinkArgs) -> CliResult<Bridge<UdpSink>> {
    let sink = UdpSink::open(endpoint).map_err(|e| CliError::input(format!("--mavlink {e}")))?;
    let config = BridgeConfig {
        rate_hz: args.mavlink_rate,
        pace: args.mavlink_pace.into(),
        frame: args.mavlink_frame.into(),
        system_id: args.mavlink_sysid,
        ..BridgeConfig::default()
    };
    Bridge::new(sink, config).map_err(|e| CliError::input(format!("--mavlink-rate: {e}")))
}

/// One line on what the bridge sent, e.g. for checking the rate and the link.
fn mavlink_line(bridge: &Bridge<UdpSink>, args: &MavlinkArgs) -> String {
    let s = bridge.stats();
    let endpoint = args.mavlink.as_ref().map(ToString::to_string).unwrap_or_default();
    let per_message = s.odometry_bytes.checked_div(s.odometry).unwrap_or(0);
    let rate = s.rate_hz().map_or_else(|| "-".to_string(), |r| format!("{r:.1}"));
    let errors = match &s.first_error {
        Some(e) => format!(", {} send errors (first: {e})", s.send_errors),
        None => String::new(),
    };
    format!(
        "mavlink: {} ODOMETRY ({per_message} B each, {rate} Hz of recording time) and {} HEARTBEAT, {} B to {endpoint} ({}){errors}\n",
        s.odometry,
        s.heartbeats,
        s.bytes,
        bridge.sink().target,
    )
}

pub(super) fn load_config(path: &Path) -> CliResult<RioConfig> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("{}: cannot read the estimator config: {e}", path.display())))?;
    let (config, renamed) =
        RioConfig::from_toml(&text).map_err(|e| CliError::input(format!("{}: {e}", path.display())))?;
    for key in renamed {
        eprintln!("rio: warning: {}: {key}", path.display());
    }
    Ok(config)
}

fn load_calibration(args: &RunArgs) -> CliResult<Option<Extrinsics>> {
    Ok(match &args.calibration {
        Some(p) => Some(read_calibration(p)?),
        None => None,
    })
}

/// The built-in simulated mission.
fn simulated(args: &RunArgs) -> CliResult<Input> {
    let sim_config = SimConfig { seed: args.seed, ..SimConfig::default() };
    let began = Instant::now();
    let sim = simulate(&sim_config).map_err(CliError::internal)?;
    let prepare_s = began.elapsed().as_secs_f64();
    let initial_extrinsics = load_calibration(args)?.unwrap_or(sim.extrinsics);
    Ok(Input {
        records: sim.records(),
        truth: sim.ground_truth.clone(),
        truth_file: None,
        initial_extrinsics,
        true_extrinsics: Some(sim.extrinsics),
        source: format!("simulated mission (seed {})", sim_config.seed),
        prepare: ("simulation", prepare_s),
        read_warnings: Vec::new(),
        trigger_timed: false,
        sim: Some(sim_config),
    })
}

/// calibration.toml beside a directory (in its parent).
fn calibration_beside(dir: &Path) -> PathBuf {
    dir.parent().unwrap_or(Path::new(".")).join(RECORDING_CALIBRATION)
}

/// A dataset directory, ROS 2 bag directory, .bag or .mcap.
fn recording(path: &Path, args: &RunArgs) -> CliResult<Input> {
    if !path.exists() {
        return Err(CliError::input(format!("{}: no such file or directory", path.display())));
    }
    // The folder holding the recording's side files (calibration.toml, sim_config.toml).
    let folder = if path.is_dir() { path.to_path_buf() } else { path.parent().unwrap_or(Path::new(".")).to_path_buf() };
    let ros = &args.ros;
    let mut opts = RosReadOptions {
        imu_topic: ros.imu_topic.clone(),
        radar_topic: ros.radar_topic.clone(),
        ground_truth: true,
        ground_truth_topic: ros.ground_truth_topic.clone(),
        trigger_topic: ros.trigger_topic.clone(),
        radar_stamp: ros.radar_stamp.into(),
        trigger_frame: ros.trigger_frame.into(),
        radar_frame_offset_ms: ros.radar_frame_offset_ms,
        baro_topic: ros.baro_topic.clone(),
        ..RosReadOptions::default()
    };
    opts.fields.doppler = ros.doppler_field.clone();
    let beside = folder.join(RECORDING_CALIBRATION);
    if !path.is_dir() && beside.is_file() {
        opts.calibration = Some(beside.clone());
    }
    // A ROS 2 bag directory: its reader looks inside the directory, then beside it.
    let looked_for = if is_ros2_bag(path) {
        format!("{} or {}", beside.display(), calibration_beside(path).display())
    } else {
        beside.display().to_string()
    };

    let began = Instant::now();
    let mut reader = open_recording(path, &opts)?;
    let counter = progress::counter("reading ");
    let mut records = Vec::new();
    for r in reader.by_ref() {
        match r {
            Ok(r) => records.push(r),
            Err(e) => {
                counter.finish_and_clear();
                return Err(e.into());
            }
        }
        if records.len() % 4096 == 0 {
            counter.set_position(records.len() as u64);
        }
    }
    counter.finish_and_clear();
    let prepare_s = began.elapsed().as_secs_f64();

    let initial_extrinsics = match load_calibration(args)? {
        Some(e) => e,
        None => reader.extrinsics().ok_or_else(|| {
            CliError::input(format!(
                "{}: no initial calibration: the recording has no {} (looked for {}); pass --calibration FILE",
                path.display(),
                RECORDING_CALIBRATION,
                looked_for
            ))
        })?,
    };
    let truth: Vec<StampedPose> =
        records.iter().filter_map(|r| if let Record::GroundTruth(p) = r { Some(*p) } else { None }).collect();
    let gt_file = folder.join(DATASET_GROUND_TRUTH);
    let truth_file = (path.is_dir() && !truth.is_empty() && gt_file.is_file()).then_some(gt_file);
    let sim_config = folder.join(SIM_CONFIG);
    // Written by `rio simulate`: the simulator's settings say what the sensors are.
    let sim = if sim_config.is_file() { Some(SimConfig::from_toml_file(&sim_config)?) } else { None };
    Ok(Input {
        records,
        truth,
        truth_file,
        initial_extrinsics,
        true_extrinsics: None,
        source: path.display().to_string(),
        prepare: ("reading", prepare_s),
        read_warnings: reader.report().warnings.iter().map(|w| format!("{w:?}")).collect(),
        trigger_timed: reader.report().scans_trigger_timed > 0,
        sim,
    })
}
