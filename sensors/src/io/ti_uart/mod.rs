//! The TI mmWave SDK 3.x out-of-box demo's UART data port (AWR1843, IWR6843 and kin): a
//! streaming parser that resynchronises on the magic word, the conversion of its frames to
//! [`RadarScan`](crate::RadarScan)s, and a reader of raw captures of the port.
//!
//! - [`frame`]: the packet layout (40-byte header, TLVs, padding to 32 bytes) and its checks.
//! - [`stream`]: [`TiUartStream`], fed bytes as they arrive, yields frames and warnings.
//! - [`convert`]: TI's axes (x right, y boresight, z up) to the radar frame (x boresight,
//!   y left, z up): `p_R = (y, -x, z)`; Doppler is TI's velocity unchanged (both positive
//!   when receding).
//! - [`capture`]: [`TiCaptureReader`], scans from a file of the port's bytes, stamped from the
//!   frame period.
//! - [`cli`]: the radar's configuration (.cfg) sent to the CLI port, every reply checked.
//!
//! SDK 2.x packets (Q-format points with Doppler bin indices) are dropped with
//! [`FrameError::UnsupportedSdk`]. docs/ti-uart.md has the layout table and the policy on bad
//! bytes.
//!
//! ```
//! use sensors::io::ti_uart::{Event, TiUartStream};
//! let mut s = TiUartStream::default();
//! s.push(&[0x02, 0x01, 0x04]); // bytes as the port delivers them
//! while let Some(ev) = s.next_event() {
//!     match ev {
//!         Event::Frame(f) => println!("frame {}: {} points", f.frame.header.frame_number, f.frame.points.len()),
//!         Event::Warning(w) => println!("{w:?}"),
//!     }
//! }
//! ```

pub mod capture;
pub mod cli;
pub mod convert;
pub mod frame;
pub mod stream;

pub use capture::{CaptureOptions, CaptureReport, TiCaptureReader};
pub use cli::{send_config, CliError, CliOutcome, CliReply, CLI_BAUD};
pub use convert::ti_to_radar;
pub use frame::DATA_BAUD;
pub use frame::{parse_frame, parse_header, Frame, FrameError, FrameHeader, SideInfo, SkippedTlv, TiPoint, MAGIC};
pub use stream::{Event, ReceivedFrame, StreamConfig, StreamWarning, TiUartStream};
