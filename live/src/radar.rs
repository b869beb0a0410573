//! The radar input of `rio live`: the .cfg sent to the CLI port, then the data port read on
//! a thread of its own, its frames parsed (sensors::io::ti_uart) into scans stamped on the
//! host clock. A port that fails (a pulled cable) is reopened every [`REOPEN_AFTER`] until
//! the stop; the stream parser resynchronises on the next magic word.

use super::event::{HostClock, Input, LiveEvent};
use sensors::io::ti_uart::{send_config, CliReply, Event, StreamConfig, TiUartStream, CLI_BAUD, DATA_BAUD};
use sensors::io::{open_serial, SerialError, SerialPort};
use std::io::{ErrorKind, Read};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;
use std::time::Duration;

/// Wait before reopening a data port that failed.
pub const REOPEN_AFTER: Duration = Duration::from_millis(500);
/// Default time from the radar's measurement to the first byte of its frame on the port:
/// the frame's chirps (about 20 ms in TI's profiles), the detection and the queue for the
/// UART. docs/live.md says how to measure it.
pub const DEFAULT_LATENCY_MS: f64 = 30.0;

/// Where the radar is and how to start it.
#[derive(Clone, Debug)]
pub struct RadarInput {
    /// The data port (a serial device or a pseudo-terminal).
    pub data_port: String,
    pub data_baud: u32,
    /// Time from the measurement to the frame's first byte, ns.
    pub latency_ns: i64,
    /// The CLI port and the .cfg's text, when the radar is to be configured at start.
    pub configure: Option<(String, String)>,
}

impl RadarInput {
    pub fn new(data_port: impl Into<String>) -> Self {
        RadarInput {
            data_port: data_port.into(),
            data_baud: DATA_BAUD,
            latency_ns: (DEFAULT_LATENCY_MS * 1e6) as i64,
            configure: None,
        }
    }
}

/// Why the radar could not be started.
#[derive(Debug, thiserror::Error)]
pub enum RadarStartError {
    #[error(transparent)]
    Serial(#[from] SerialError),
    #[error(transparent)]
    Config(#[from] sensors::io::ti_uart::CliError),
}

/// Sends the .cfg to the CLI port (when configured), every reply checked.
pub fn configure(input: &RadarInput) -> Result<Vec<CliReply>, RadarStartError> {
    let Some((port, cfg)) = &input.configure else { return Ok(Vec::new()) };
    let mut cli = open_serial(port, CLI_BAUD)?;
    Ok(send_config(&mut cli, cfg, sensors::io::ti_uart::cli::DEFAULT_REPLY_TIMEOUT)?)
}

/// Reads the data port until `stop`, sending scans and warnings to `tx`. Opens the port
/// first, so a wrong path is an error at once rather than a warning later.
pub fn spawn(
    input: RadarInput,
    clock: HostClock,
    tx: Sender<LiveEvent>,
    stop: Arc<AtomicBool>,
) -> Result<std::thread::JoinHandle<()>, RadarStartError> {
    let port = open_serial(&input.data_port, input.data_baud)?;
    let thread =
        std::thread::Builder::new().name("radar".into()).spawn(move || read_loop(input, port, clock, tx, stop));
    Ok(thread.expect("the radar thread starts"))
}

fn read_loop(
    input: RadarInput,
    mut port: Box<dyn SerialPort>,
    clock: HostClock,
    tx: Sender<LiveEvent>,
    stop: Arc<AtomicBool>,
) {
    let mut stream = TiUartStream::new(StreamConfig { baud: Some(input.data_baud), ..StreamConfig::default() });
    let mut buf = vec![0u8; 8192];
    let warn = |text: String| tx.send(LiveEvent::Warning { input: Input::Radar, text }).is_ok();
    while !stop.load(Ordering::Relaxed) {
        match port.read(&mut buf) {
            Ok(0) => std::thread::sleep(Duration::from_millis(2)),
            Ok(n) => stream.push_received(&buf[..n], eskf::Time(clock.now_ns())),
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted) => {}
            Err(e) => {
                stream.finish();
                if !forward(&mut stream, &input, &tx) || !warn(format!("data port {}: {e}; reopening", input.data_port))
                {
                    return;
                }
                match reopen(&input, &stop) {
                    Some(p) => port = p,
                    None => return,
                }
                continue;
            }
        }
        if !forward(&mut stream, &input, &tx) {
            return; // the estimator's thread has gone
        }
    }
}

/// Hands the parsed frames and warnings on; false once nobody listens.
fn forward(stream: &mut TiUartStream, input: &RadarInput, tx: &Sender<LiveEvent>) -> bool {
    while let Some(event) = stream.next_event() {
        let sent = match event {
            Event::Frame(f) => match f.scan(input.latency_ns) {
                Some(scan) => tx.send(LiveEvent::Scan { scan }),
                None => Ok(()),
            },
            Event::Warning(w) => tx.send(LiveEvent::Warning { input: Input::Radar, text: w.to_string() }),
        };
        if sent.is_err() {
            return false;
        }
    }
    true
}

fn reopen(input: &RadarInput, stop: &AtomicBool) -> Option<Box<dyn SerialPort>> {
    while !stop.load(Ordering::Relaxed) {
        std::thread::sleep(REOPEN_AFTER);
        if let Ok(p) = open_serial(&input.data_port, input.data_baud) {
            return Some(p);
        }
    }
    None
}
