//! The autopilot's clock seen from the host: `rio live` runs the estimator in the
//! autopilot's time (its IMU stamps, and the ODOMETRY it sends back), so a radar scan
//! stamped on the host's clock is moved by the offset `o = t_autopilot − t_host`.
//!
//! Two sources of `o`, the better one used:
//! - **TIMESYNC** round trips (PX4 and ArduPilot answer them): a request sent at host time
//!   `ts1` comes back at `t_r` with the autopilot's time `tc1`, so
//!   `o = tc1 − (ts1 + t_r)/2` to within half the asymmetry of the round trip. The estimate
//!   is that of the shortest round trip in the window (the least delayed one).
//! - **Receive times** of IMU messages: a reading stamped `r` arrives at host time `h` after
//!   a latency `λ ≥ 0`, so `r − h = o − λ ≤ o`, and the largest `r − h` in the window is `o`
//!   minus the smallest latency. The smallest latency stays in the estimate (a fraction of
//!   a millisecond on a wired link; the radar time offset estimated by the filter,
//!   docs/rio-models.md "Radar time offset", takes up what remains).
//!
//! Both keep only samples of the last [`WINDOW_NS`] of host time, so a slow drift of one
//! clock against the other is followed. An autopilot stamp that goes backwards by more than
//! [`REBOOT_NS`] is a reboot: the window restarts.

use std::collections::VecDeque;

/// Host time over which offset samples are kept, ns.
pub const WINDOW_NS: i64 = 10_000_000_000;
/// Longest TIMESYNC round trip taken, ns (longer ones say more about the link than the clock).
pub const MAX_ROUND_TRIP_NS: i64 = 50_000_000;
/// A backwards step of the autopilot's stamps this large is a reboot, ns.
pub const REBOOT_NS: i64 = 1_000_000_000;

/// Where the current offset comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ClockSource {
    None,
    ReceiveTime,
    Timesync,
}

/// One offset sample: host time, offset, and its quality (smaller is better).
#[derive(Clone, Copy, Debug)]
struct Sample {
    host_ns: i64,
    offset_ns: i64,
    badness: i64,
}

/// A sliding window that yields the best sample (least `badness`) of the last [`WINDOW_NS`].
#[derive(Clone, Debug, Default)]
struct BestOfWindow {
    /// Monotone in badness from front to back: a newer, better sample evicts worse older ones.
    samples: VecDeque<Sample>,
}

impl BestOfWindow {
    fn push(&mut self, s: Sample) {
        while self.samples.back().is_some_and(|b| b.badness >= s.badness) {
            self.samples.pop_back();
        }
        self.samples.push_back(s);
        while self.samples.front().is_some_and(|f| s.host_ns - f.host_ns > WINDOW_NS) {
            self.samples.pop_front();
        }
    }

    fn best(&self) -> Option<&Sample> {
        self.samples.front()
    }
}

/// The estimate of `t_autopilot − t_host`.
#[derive(Clone, Debug, Default)]
pub struct AutopilotClock {
    receive: BestOfWindow,
    timesync: BestOfWindow,
    last_remote_ns: Option<i64>,
    reboots: usize,
}

impl AutopilotClock {
    pub fn new() -> Self {
        Self::default()
    }

    /// An IMU reading stamped `remote_ns` (autopilot clock) received at `host_ns`.
    pub fn on_reading(&mut self, remote_ns: i64, host_ns: i64) {
        if self.last_remote_ns.is_some_and(|last| remote_ns < last - REBOOT_NS) {
            *self = AutopilotClock { reboots: self.reboots + 1, ..Self::default() };
        }
        self.last_remote_ns = Some(remote_ns);
        // The largest r − h is the least delayed: badness is the negated sample.
        let offset_ns = remote_ns - host_ns;
        self.receive.push(Sample { host_ns, offset_ns, badness: -offset_ns });
    }

    /// A TIMESYNC reply: the autopilot's `tc1` for our request sent at host time `ts1`,
    /// received at `host_ns`. Returns false (and keeps nothing) for a round trip that is
    /// negative or longer than [`MAX_ROUND_TRIP_NS`].
    pub fn on_timesync_reply(&mut self, tc1: i64, ts1: i64, host_ns: i64) -> bool {
        let round_trip = host_ns - ts1;
        if !(0..=MAX_ROUND_TRIP_NS).contains(&round_trip) {
            return false;
        }
        let offset_ns = tc1 - ts1 - round_trip / 2;
        self.timesync.push(Sample { host_ns, offset_ns, badness: round_trip });
        true
    }

    /// `t_autopilot − t_host`, ns, and where it comes from (TIMESYNC when it has answered
    /// within the window).
    pub fn offset_ns(&self) -> Option<(i64, ClockSource)> {
        if let Some(s) = self.timesync.best() {
            return Some((s.offset_ns, ClockSource::Timesync));
        }
        self.receive.best().map(|s| (s.offset_ns, ClockSource::ReceiveTime))
    }

    /// Host time `host_ns` on the autopilot's clock.
    pub fn to_autopilot(&self, host_ns: i64) -> Option<i64> {
        self.offset_ns().map(|(o, _)| host_ns + o)
    }

    /// Times the autopilot's stamps jumped back (reboots) so far.
    pub fn reboots(&self) -> usize {
        self.reboots
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MS: i64 = 1_000_000;

    #[test]
    fn receive_times_give_the_offset_less_the_smallest_latency() {
        let mut c = AutopilotClock::new();
        let offset = -5_000 * MS; // the autopilot booted 5 s after the host clock's zero
        for k in 0..200 {
            let remote = 5 * MS * k;
            let latency = MS / 2 + (k * 7919 % 13) * MS / 4; // 0.5 .. 3.5 ms
            c.on_reading(remote, remote - offset + latency);
        }
        let (o, source) = c.offset_ns().unwrap();
        assert_eq!(source, ClockSource::ReceiveTime);
        assert_eq!(o, offset - MS / 2);
        assert_eq!(c.to_autopilot(10_000 * MS), Some(10_000 * MS + offset - MS / 2));
    }

    #[test]
    fn timesync_takes_over_with_its_shortest_round_trip() {
        let mut c = AutopilotClock::new();
        c.on_reading(0, 7_000 * MS);
        let offset = -7_000 * MS;
        // Round trips of 4, 2 (symmetric) and 9 ms.
        for (sent, rtt) in [(7_100 * MS, 4 * MS), (7_200 * MS, 2 * MS), (7_300 * MS, 9 * MS)] {
            assert!(c.on_timesync_reply(sent + rtt / 2 + offset, sent, sent + rtt));
        }
        assert_eq!(c.offset_ns(), Some((offset, ClockSource::Timesync)));
        assert!(!c.on_timesync_reply(0, 8_000 * MS, 7_900 * MS), "a reply before its request");
        assert!(!c.on_timesync_reply(0, 8_000 * MS, 8_100 * MS), "a 100 ms round trip");
    }

    #[test]
    fn old_samples_leave_the_window_and_a_reboot_restarts_it() {
        let mut c = AutopilotClock::new();
        c.on_reading(0, 0); // offset 0 with no latency: the best sample, for WINDOW_NS
        for k in 1..=30 {
            let host = k * 500 * MS;
            c.on_reading(host - 2 * MS, host); // offset 0, latency 2 ms
        }
        assert_eq!(c.offset_ns().unwrap().0, -2 * MS, "the 0 ms sample aged out after 10 s");
        c.on_reading(0, 16_000 * MS);
        assert_eq!(c.reboots(), 1);
        assert_eq!(c.offset_ns().unwrap().0, -16_000 * MS);
    }
}
