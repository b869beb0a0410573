//! The radar's configuration (.cfg) sent to the demo's CLI port, one command at a time,
//! each reply checked.
//!
//! The out-of-box demo reads commands at 115200 baud, echoes each one and answers `Done`
//! when it took it; a refused command gets `Error <code>` (a bad argument or an order the
//! demo does not accept) or `'<cmd>' is not recognized as a CLI command`; a command with
//! nothing to do, like `sensorStop` on a stopped sensor, gets `Ignored: ...`. Lines of the
//! file that are empty or start with `%` are comments and are not sent. The last command
//! of a .cfg is `sensorStart`, after which the data port streams frames.

use std::io::{ErrorKind, Read, Write};
use std::time::{Duration, Instant};

/// The CLI port's baud rate in the out-of-box demo.
pub const CLI_BAUD: u32 = 115_200;
/// How long a command may take to answer; `sensorStart` and `calibData` take longest
/// (a few hundred ms on an IWR6843).
pub const DEFAULT_REPLY_TIMEOUT: Duration = Duration::from_secs(2);

/// What the radar said to one command.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CliReply {
    /// 1-based line of the .cfg.
    pub line: usize,
    pub command: String,
    pub outcome: CliOutcome,
    /// The reply's text, without the echo and the prompt.
    pub reply: String,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CliOutcome {
    Done,
    /// Accepted with nothing to do (`Ignored: ...`).
    Ignored,
}

/// Why the configuration did not go through, saying which line.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    #[error("radar CLI port: {what}: {source}")]
    Io { what: String, source: std::io::Error },
    #[error("the radar refused line {line} of the configuration, '{command}': {reply}")]
    Refused { line: usize, command: String, reply: String },
    #[error("the radar did not answer line {line} of the configuration, '{command}', within {waited:?} (heard: {heard:?}); is this the CLI port (not the data port), at {CLI_BAUD} baud?")]
    NoReply { line: usize, command: String, waited: Duration, heard: String },
}

/// The commands of a .cfg: (1-based line, command), comments and blank lines left out.
pub fn commands(cfg: &str) -> Vec<(usize, String)> {
    cfg.lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('%'))
        .map(|(i, l)| (i, l.to_string()))
        .collect()
}

/// Sends every command of `cfg` to `port` and waits for each reply, up to `timeout` per
/// command; stops at the first refused or unanswered one. `port` reads with a short timeout
/// of its own (a serial port opened by [`open_serial`](crate::io::open_serial) does), returning
/// `TimedOut` or `WouldBlock` when nothing arrived.
pub fn send_config<P: Read + Write>(port: &mut P, cfg: &str, timeout: Duration) -> Result<Vec<CliReply>, CliError> {
    let mut replies = Vec::new();
    for (line, command) in commands(cfg) {
        port.write_all(format!("{command}\n").as_bytes())
            .and_then(|_| port.flush())
            .map_err(|source| CliError::Io { what: format!("writing line {line}"), source })?;
        replies.push(await_reply(port, line, &command, timeout)?);
    }
    Ok(replies)
}

fn await_reply<P: Read>(port: &mut P, line: usize, command: &str, timeout: Duration) -> Result<CliReply, CliError> {
    let began = Instant::now();
    let mut heard = Vec::new();
    let mut chunk = [0u8; 256];
    loop {
        let text = String::from_utf8_lossy(&heard).into_owned();
        if let Some((outcome, reply)) = judge(&text, command) {
            return match outcome {
                Ok(outcome) => Ok(CliReply { line, command: command.to_string(), outcome, reply }),
                Err(()) => Err(CliError::Refused { line, command: command.to_string(), reply }),
            };
        }
        if began.elapsed() >= timeout {
            return Err(CliError::NoReply { line, command: command.to_string(), waited: timeout, heard: text });
        }
        match port.read(&mut chunk) {
            Ok(0) => std::thread::sleep(Duration::from_millis(5)),
            Ok(n) => heard.extend_from_slice(&chunk[..n]),
            Err(e) if matches!(e.kind(), ErrorKind::TimedOut | ErrorKind::WouldBlock | ErrorKind::Interrupted) => {}
            Err(source) => return Err(CliError::Io { what: format!("reading the reply to line {line}"), source }),
        }
    }
}

/// The verdict on what the port said so far, once a reply line is complete.
fn judge(text: &str, command: &str) -> Option<(Result<CliOutcome, ()>, String)> {
    // What follows the command's echo: the rest of the previous prompt may come before it.
    let text = text.find(command).map_or(text, |i| &text[i + command.len()..]);
    let lines: Vec<&str> = text.lines().map(|l| l.trim().trim_start_matches("mmwDemo:/>").trim()).collect();
    // The last line is only final once a line break or the prompt follows it.
    let complete =
        if text.ends_with('\n') || text.ends_with("mmwDemo:/>") { lines.len() } else { lines.len().saturating_sub(1) };
    let said: Vec<&str> = lines[..complete].iter().copied().filter(|l| !l.is_empty()).collect();
    let reply = said.join(" / ");
    for l in &said {
        if *l == "Done" {
            return Some((Ok(CliOutcome::Done), reply));
        }
        if l.starts_with("Ignored") {
            return Some((Ok(CliOutcome::Ignored), reply));
        }
        if l.starts_with("Error") || l.contains("not recognized as a CLI command") || l.starts_with("Skipped") {
            return Some((Err(()), reply));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::VecDeque;

    /// A radar CLI that answers each command from a script, a few bytes per read.
    struct FakeCli {
        answers: VecDeque<&'static str>,
        pending: Vec<u8>,
        written: String,
    }

    impl Write for FakeCli {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            let cmd = String::from_utf8_lossy(buf).trim().to_string();
            self.written.push_str(&cmd);
            self.written.push('\n');
            let answer = self.answers.pop_front().unwrap_or("");
            self.pending.extend(format!("{cmd}\r\n{answer}mmwDemo:/>").bytes());
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    impl Read for FakeCli {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.pending.is_empty() {
                return Err(ErrorKind::TimedOut.into());
            }
            let n = self.pending.len().min(buf.len()).min(3);
            buf[..n].copy_from_slice(&self.pending[..n]);
            self.pending.drain(..n);
            Ok(n)
        }
    }

    fn fake(answers: &[&'static str]) -> FakeCli {
        FakeCli { answers: answers.iter().copied().collect(), pending: Vec::new(), written: String::new() }
    }

    const CFG: &str = "% a comment\r\nsensorStop\r\n\r\nflushCfg\r\nprofileCfg 0 60 7 3 24 0 0 166 1 256 12500 0 0 158\r\nsensorStart\r\n";

    #[test]
    fn every_command_is_sent_and_its_reply_read() {
        let mut port = fake(&["Ignored: Sensor is already stopped\r\n", "Done\r\n", "Done\r\n", "Done\r\n"]);
        let replies = send_config(&mut port, CFG, Duration::from_millis(200)).unwrap();
        assert_eq!(
            port.written,
            "sensorStop\nflushCfg\nprofileCfg 0 60 7 3 24 0 0 166 1 256 12500 0 0 158\nsensorStart\n"
        );
        let lines: Vec<usize> = replies.iter().map(|r| r.line).collect();
        assert_eq!(lines, [2, 4, 5, 6]);
        assert_eq!(replies[0].outcome, CliOutcome::Ignored);
        assert!(replies[1..].iter().all(|r| r.outcome == CliOutcome::Done && r.reply == "Done"));
    }

    #[test]
    fn a_refused_command_names_its_line_and_stops_the_rest() {
        let mut port = fake(&["Done\r\n", "Done\r\n", "Error -1\r\n"]);
        match send_config(&mut port, CFG, Duration::from_millis(200)) {
            Err(CliError::Refused { line: 5, command, reply }) => {
                assert!(command.starts_with("profileCfg"));
                assert_eq!(reply, "Error -1");
            }
            other => panic!("{other:?}"),
        }
        assert!(!port.written.contains("sensorStart"));
        let mut port = fake(&["'sensorStopp' is not recognized as a CLI command\r\n"]);
        assert!(matches!(
            send_config(&mut port, "sensorStopp\n", Duration::from_millis(200)),
            Err(CliError::Refused { line: 1, .. })
        ));
    }

    #[test]
    fn silence_is_an_error_that_says_what_was_heard() {
        // The demo echoes the command and shows its prompt, but says nothing of its own.
        let mut port = fake(&[]);
        match send_config(&mut port, "sensorStop\n", Duration::from_millis(50)) {
            Err(e @ CliError::NoReply { .. }) => assert!(e.to_string().contains("CLI port"), "{e}"),
            other => panic!("{other:?}"),
        }
    }
}
