//! `rio live`: the TI radar's UART and the autopilot's MAVLink in, the estimate out as
//! ODOMETRY and, at the stop (Ctrl-C or --duration), into an output folder (docs/live.md).

use super::args::{MavFrameArg, PaceArg};
use super::error::{CliError, CliResult};
use super::output::{create_dir, write_outputs};
use super::reports::{write_reports, ReportInputs};
use clap::Args;
use rio::RioConfig;
use rio_batch::run::RunOutput;
use rio_live::{radar, run_session, AutopilotLink, HostClock, RadarInput, SessionConfig, SessionOutcome, Status};
use rio_mavlink::{Bridge, BridgeConfig, Endpoint, UdpSink};
use sensors::io::read_calibration;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{mpsc, Arc};
use std::time::Duration;

pub const LIVE_EXAMPLES: &str = "\
Examples:
  rio live --radar /dev/ttyACM1 --radar-cli /dev/ttyACM0 --radar-cfg profile.cfg \\
           --imu udp:0.0.0.0:14550 --mavlink udp:127.0.0.1:14580 --calibration calibration.toml
  rio live --radar /dev/ttyUSB1 --imu serial:/dev/ttyAMA0:921600 --calibration cal.toml --duration 60

Stops on Ctrl-C (or after --duration), fuses what is queued and writes the output folder.
The status line: docs/live.md.";

/// Options of `rio live`.
#[derive(Debug, Args)]
pub struct LiveArgs {
    /// The radar's data port (TI mmWave SDK 3.x out-of-box demo), e.g. /dev/ttyACM1.
    #[arg(long, value_name = "DEVICE")]
    pub radar: String,
    /// The data port's baud rate.
    #[arg(long, value_name = "BAUD", default_value_t = sensors::io::ti_uart::DATA_BAUD)]
    pub radar_baud: u32,
    /// The radar's CLI port, e.g. /dev/ttyACM0, to send --radar-cfg to at start.
    #[arg(long, value_name = "DEVICE", requires = "radar_cfg")]
    pub radar_cli: Option<String>,
    /// The radar configuration (.cfg from TI's mmWave demo visualizer) sent to --radar-cli.
    #[arg(long, value_name = "FILE", requires = "radar_cli")]
    pub radar_cfg: Option<PathBuf>,
    /// Time from a radar frame's measurement to its first byte on the data port, ms.
    #[arg(long, value_name = "MS", default_value_t = radar::DEFAULT_LATENCY_MS)]
    pub radar_latency_ms: f64,
    /// The autopilot's MAVLink: udp:ADDRESS:PORT to listen on (e.g. udp:0.0.0.0:14550) or
    /// serial:DEVICE:BAUD. HIGHRES_IMU (or SCALED_IMU) is read from it; TIMESYNC is asked.
    #[arg(long, value_name = "LINK", value_parser = parse_link)]
    pub imu: AutopilotLink,
    /// Initial radar-to-IMU extrinsics, a calibration.toml.
    #[arg(long, value_name = "FILE")]
    pub calibration: PathBuf,
    /// Estimator settings, a TOML file of rio::RioConfig. Default: the built-in settings.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Send the estimate as MAVLink 2 ODOMETRY (and a 1 Hz HEARTBEAT) to udp:HOST:PORT.
    #[arg(long, value_name = "udp:HOST:PORT", value_parser = parse_endpoint)]
    pub mavlink: Option<Endpoint>,
    /// The pose's frame_id (as `rio run --mavlink-frame`).
    #[arg(long, value_enum, value_name = "FRAME", default_value_t = MavFrameArg::LocalFrd)]
    pub mavlink_frame: MavFrameArg,
    /// MAVLink system id: the vehicle's.
    #[arg(long, value_name = "ID", default_value_t = 1, value_parser = clap::value_parser!(u8).range(1..))]
    pub mavlink_sysid: u8,
    /// Estimates per second sent as ODOMETRY and kept for the output folder.
    #[arg(long, value_name = "HZ", default_value_t = rio_mavlink::bridge::DEFAULT_RATE_HZ)]
    pub rate: f64,
    /// Output folder, written at the stop.
    #[arg(long, value_name = "DIR", default_value = "rio-live")]
    pub out: PathBuf,
    /// Stop after this many seconds.
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
}

fn parse_link(s: &str) -> Result<AutopilotLink, rio_live::AutopilotLinkError> {
    s.parse()
}

fn parse_endpoint(s: &str) -> Result<Endpoint, String> {
    s.parse().map_err(|e: rio_mavlink::EndpointError| e.to_string())
}

/// Every warning of the session, one per line (the summary shows the first few).
pub const WARNINGS_FILE: &str = "warnings.txt";

/// Runs `rio live` with `args`.
pub fn live_command(args: &LiveArgs) -> CliResult<()> {
    let estimator = match &args.config {
        Some(path) => super::run::load_config(path)?,
        None => RioConfig::default(),
    };
    let extrinsics = read_calibration(&args.calibration)?;
    if !(args.rate.is_finite() && args.rate > 0.0 && args.rate <= 1000.0) {
        return Err(CliError::input(format!("--rate {}: must be in (0, 1000] Hz", args.rate)));
    }
    let duration = match args.duration {
        Some(d) if d.is_finite() && d > 0.0 => Some(Duration::from_secs_f64(d)),
        Some(d) => return Err(CliError::input(format!("--duration {d}: must be a positive number of seconds"))),
        None => None,
    };
    let mut bridge = match &args.mavlink {
        Some(endpoint) => Some(open_bridge(endpoint, args)?),
        None => None,
    };
    create_dir(&args.out)?;
    let radar = radar_input(args)?;
    let replies = radar::configure(&radar).map_err(|e| CliError::input(format!("--radar-cfg: {e}")))?;
    if !replies.is_empty() {
        eprintln!("rio live: the radar took {} configuration commands", replies.len());
    }

    let stop = Arc::new(AtomicBool::new(false));
    let on_signal = stop.clone();
    ctrlc::set_handler(move || on_signal.store(true, Ordering::Relaxed))
        .map_err(|e| CliError::internal(format!("cannot catch Ctrl-C: {e}")))?;
    let clock = HostClock::start();
    let (tx, rx) = mpsc::channel();
    let radar_thread =
        radar::spawn(radar, clock, tx.clone(), stop.clone()).map_err(|e| CliError::input(format!("--radar: {e}")))?;
    let autopilot_thread = rio_live::autopilot::spawn(&args.imu, args.mavlink_sysid, clock, tx, stop.clone())
        .map_err(|e| CliError::input(format!("--imu: {e}")))?;

    let config = SessionConfig { estimator, extrinsics, record_rate_hz: args.rate, duration };
    let mut printer = StatusPrinter::new();
    let outcome = run_session(config, clock, rx, &stop, bridge.as_mut(), &mut |s| printer.print(s));
    stop.store(true, Ordering::Relaxed);
    printer.done();
    let _ = (radar_thread.join(), autopilot_thread.join());
    let outcome = outcome.map_err(|e| CliError::internal(format!("estimator: {e}")))?;
    write_live_output(args, &outcome, bridge.as_ref())
}

fn radar_input(args: &LiveArgs) -> CliResult<RadarInput> {
    let configure = match (&args.radar_cli, &args.radar_cfg) {
        (Some(port), Some(path)) => {
            let text = std::fs::read_to_string(path).map_err(|e| {
                CliError::input(format!("{}: cannot read the radar configuration: {e}", path.display()))
            })?;
            Some((port.clone(), text))
        }
        _ => None,
    };
    if !(args.radar_latency_ms.is_finite() && (0.0..=1000.0).contains(&args.radar_latency_ms)) {
        return Err(CliError::input(format!("--radar-latency-ms {}: must be in [0, 1000]", args.radar_latency_ms)));
    }
    Ok(RadarInput {
        data_port: args.radar.clone(),
        data_baud: args.radar_baud,
        latency_ns: (args.radar_latency_ms * 1e6).round() as i64,
        configure,
    })
}

fn open_bridge(endpoint: &Endpoint, args: &LiveArgs) -> CliResult<Bridge<UdpSink>> {
    let sink = UdpSink::open(endpoint).map_err(|e| CliError::input(format!("--mavlink {e}")))?;
    let config = BridgeConfig {
        rate_hz: args.rate,
        pace: PaceArg::Fast.into(),
        frame: args.mavlink_frame.into(),
        system_id: args.mavlink_sysid,
        ..BridgeConfig::default()
    };
    Bridge::new(sink, config).map_err(|e| CliError::input(format!("--rate: {e}")))
}

/// The output folder of the session, as `rio run` writes it (without ground truth).
fn write_live_output(args: &LiveArgs, outcome: &SessionOutcome, bridge: Option<&Bridge<UdpSink>>) -> CliResult<()> {
    let text = live_summary(args, outcome, bridge);
    let Some(run) = &outcome.run else {
        std::fs::write(args.out.join(super::reports::SUMMARY_FILE), &text)
            .map_err(|e| CliError::input(format!("{}: cannot write: {e}", args.out.display())))?;
        super::print_stdout(&text);
        return Err(CliError::input("the filter never started: no rest period in the IMU data (see the status above)"));
    };
    write_outputs(&args.out, run, None)?;
    let warnings = args.out.join(WARNINGS_FILE);
    let mut listed = warning_lines(outcome, run).join("\n");
    listed.push('\n');
    std::fs::write(&warnings, listed)
        .map_err(|e| CliError::input(format!("{}: cannot write: {e}", warnings.display())))?;
    let plots = rio_report::PlotInputs { run, truth: &[], true_extrinsics: None };
    write_reports(&args.out, &ReportInputs { summary: &text, metrics: None, plots: Some(plots) })?;
    super::print_stdout(&format!("{text}output: {}\n", args.out.display()));
    Ok(())
}

/// Every warning of the session in words: the inputs', as they came, then the estimator's.
fn warning_lines(outcome: &SessionOutcome, run: &RunOutput) -> Vec<String> {
    let inputs = outcome.input_warnings.iter().map(ToString::to_string);
    inputs.chain(run.warnings.iter().map(ToString::to_string)).collect()
}

fn live_summary(args: &LiveArgs, outcome: &SessionOutcome, bridge: Option<&Bridge<UdpSink>>) -> String {
    let mut s = format!("rio live: radar {} and autopilot {}\n", args.radar, args.imu);
    s.push_str(&format!("  last status: {}\n", outcome.status.line(400)));
    if let Some(run) = &outcome.run {
        let scans = run.scans.len();
        let doppler = run.scans.iter().filter(|r| r.updates("doppler").accepted > 0).count();
        s.push_str(&format!(
            "  fused {scans} scans ({doppler} with a Doppler update) and {} IMU readings; {} scans came before the start\n",
            run.imu_steps, outcome.scans_before_start
        ));
        let e = &run.final_extrinsics;
        let t = e.translation;
        s.push_str(&format!(
            "  final extrinsics: t = [{:.3}, {:.3}, {:.3}] m, q (xyzw) = [{:.4}, {:.4}, {:.4}, {:.4}]\n",
            t.x, t.y, t.z, e.rotation.i, e.rotation.j, e.rotation.k, e.rotation.w
        ));
        if let Some(d) = run.passes.first().filter(|p| p.beyond_prior).map(|p| p.departure) {
            s.push_str(&format!(
                "  the calibration moved {:.3} m {:.2} deg, beyond its prior (χ² {:.1} in the prior's σ): start the next flight from {}\n",
                d.translation_m,
                d.rotation_deg,
                d.in_prior,
                args.out.join("calibration.toml").display()
            ));
        }
        let warnings = warning_lines(outcome, run);
        for w in warnings.iter().take(5) {
            s.push_str(&format!("  warning: {w}\n"));
        }
        if warnings.len() > 5 {
            s.push_str(&format!("  ... and {} more warnings ({WARNINGS_FILE})\n", warnings.len() - 5));
        }
    }
    if let Some(b) = bridge {
        let st = b.stats();
        s.push_str(&format!(
            "  mavlink: {} ODOMETRY and {} HEARTBEAT to {}\n",
            st.odometry,
            st.heartbeats,
            b.sink().target
        ));
    }
    s
}

/// The status line on stderr: rewritten in place on a terminal, one line every 5 s otherwise.
struct StatusPrinter {
    terminal: bool,
    count: usize,
}

impl StatusPrinter {
    fn new() -> Self {
        StatusPrinter { terminal: std::io::stderr().is_terminal(), count: 0 }
    }

    fn print(&mut self, s: &Status) {
        self.count += 1;
        if self.terminal {
            eprint!("\r\x1b[2K{}", s.line(terminal_width()));
        } else if self.count % 5 == 1 {
            eprintln!("{}", s.line(400));
        }
    }

    fn done(&self) {
        if self.terminal && self.count > 0 {
            eprintln!();
        }
    }
}

fn terminal_width() -> usize {
    std::env::var("COLUMNS").ok().and_then(|c| c.parse().ok()).unwrap_or(160)
}
