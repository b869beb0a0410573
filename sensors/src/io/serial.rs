//! Serial ports (the `serialport` crate, without its libudev port enumeration: ports are
//! named, not listed): the TI radar's CLI and data ports (super::ti_uart) and an autopilot's
//! MAVLink telemetry port.

pub use serialport::SerialPort;
use std::time::Duration;
/// How long a read waits for bytes before returning `TimedOut` (so a reader can notice a
/// stop request, and a pulled cable shows as silence, not as a hang).
pub const READ_TIMEOUT: Duration = Duration::from_millis(50);

/// A port that cannot be opened, saying which and why.
#[derive(Debug, thiserror::Error)]
#[error("cannot open the serial port {path} at {baud} baud: {reason}")]
pub struct SerialError {
    pub path: String,
    pub baud: u32,
    pub reason: String,
}

/// Opens `path` at `baud`, 8N1, no flow control, reads timing out after [`READ_TIMEOUT`].
/// A pseudo-terminal opens the same way (the tests replay recordings through one).
pub fn open_serial(path: &str, baud: u32) -> Result<Box<dyn serialport::SerialPort>, SerialError> {
    serialport::new(path, baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(READ_TIMEOUT)
        .open()
        .map_err(|e| SerialError { path: path.to_string(), baud, reason: e.to_string() })
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use crate::io::ti_uart::DATA_BAUD;
    use std::io::{Read, Write};

    #[test]
    fn a_pseudo_terminal_opens_at_the_data_rate_and_carries_bytes() {
        let (mut master, slave) = serialport::TTYPort::pair().expect("a pseudo-terminal pair");
        let name = serialport::SerialPort::name(&slave).expect("the slave's path");
        let mut port = open_serial(&name, DATA_BAUD).unwrap();
        master.write_all(&[2, 1, 4, 3, 6, 5, 8, 7]).unwrap();
        let mut got = Vec::new();
        let mut buf = [0u8; 16];
        while got.len() < 8 {
            match port.read(&mut buf) {
                Ok(n) => got.extend_from_slice(&buf[..n]),
                Err(e) => panic!("{e}"),
            }
        }
        assert_eq!(got, [2, 1, 4, 3, 6, 5, 8, 7]);
        let Err(e) = open_serial("/dev/no-such-radar", DATA_BAUD) else { panic!("opened a port that does not exist") };
        assert!(e.to_string().contains("/dev/no-such-radar"), "{e}");
    }
}
