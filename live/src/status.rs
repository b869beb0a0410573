//! The one-line status of `rio live`, once a second, for a person in the field (docs/live.md
//! explains each field):
//!
//! ```text
//! running 42 s | IMU 200 Hz | radar 10.2 Hz, 31 ms behind | Doppler 98 % | trails 61 % | clock timesync -1.2 ms | warnings 3: data port ...
//! ```

use rio_mavlink::clock::ClockSource;
use std::collections::VecDeque;

/// Where the session is.
#[derive(Clone, Debug, PartialEq)]
pub enum Phase {
    /// No IMU reading yet.
    WaitingForImu,
    /// IMU readings come, but the vehicle has not rested long enough to start (why not).
    WaitingForRest(String),
    Running,
}

/// One second's view of the session.
#[derive(Clone, Debug, PartialEq)]
pub struct Status {
    pub phase: Phase,
    /// Host seconds since the session began.
    pub elapsed_s: f64,
    /// IMU readings and radar scans per second over the last second.
    pub imu_hz: f64,
    pub radar_hz: f64,
    /// How far the newest IMU reading was ahead of each scan when it arrived (median over
    /// the last second), ms: the radar's latency plus the transport.
    pub scan_age_ms: Option<f64>,
    /// Share of the last 10 s of scans with a Doppler update accepted, and with a trail or
    /// landmark update accepted, %.
    pub doppler_pct: Option<f64>,
    pub distance_pct: Option<f64>,
    /// `t_autopilot − t_host` and where it comes from.
    pub clock: Option<(f64, ClockSource)>,
    pub warnings: usize,
    pub last_warning: Option<String>,
}

impl Status {
    /// The line, at most `width` characters (the last warning is cut to fit).
    pub fn line(&self, width: usize) -> String {
        let phase = match &self.phase {
            Phase::WaitingForImu => "waiting for IMU".to_string(),
            Phase::WaitingForRest(why) => format!("waiting for rest ({why})"),
            Phase::Running => "running".to_string(),
        };
        let mut parts = vec![format!("{phase} {:.0} s", self.elapsed_s), format!("IMU {:.0} Hz", self.imu_hz)];
        let age = self.scan_age_ms.map_or(String::new(), |a| format!(", {a:.0} ms behind"));
        parts.push(format!("radar {:.1} Hz{age}", self.radar_hz));
        let pct = |name: &str, p: Option<f64>| p.map(|p| format!("{name} {p:.0} %"));
        parts.extend(pct("Doppler", self.doppler_pct));
        parts.extend(pct("trails", self.distance_pct));
        if let Some((offset_ms, source)) = self.clock {
            let from = match source {
                ClockSource::Timesync => "timesync",
                ClockSource::ReceiveTime => "receive time",
                ClockSource::None => "none",
            };
            parts.push(format!("clock {from} {offset_ms:+.1} ms"));
        }
        let mut line = parts.join(" | ");
        if self.warnings > 0 {
            line.push_str(&format!(" | warnings {}", self.warnings));
            if let Some(w) = &self.last_warning {
                line.push_str(": ");
                line.push_str(w);
            }
        }
        if line.chars().count() > width {
            line = line.chars().take(width.saturating_sub(1)).collect::<String>() + "…";
        }
        line
    }
}

/// Counts over a sliding window of host time.
#[derive(Clone, Debug, Default)]
pub struct Window {
    /// (host ns, value)
    items: VecDeque<(i64, f64)>,
}

impl Window {
    pub fn push(&mut self, t_ns: i64, value: f64) {
        self.items.push_back((t_ns, value));
    }

    /// Drops what is older than `span_ns` before `now_ns`.
    pub fn trim(&mut self, now_ns: i64, span_ns: i64) {
        while self.items.front().is_some_and(|(t, _)| now_ns - t > span_ns) {
            self.items.pop_front();
        }
    }

    pub fn len(&self) -> usize {
        self.items.len()
    }

    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    pub fn mean(&self) -> Option<f64> {
        (!self.is_empty()).then(|| self.items.iter().map(|(_, v)| v).sum::<f64>() / self.len() as f64)
    }

    pub fn median(&self) -> Option<f64> {
        let mut v: Vec<f64> = self.items.iter().map(|(_, v)| *v).collect();
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| v[v.len() / 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_says_everything_and_fits() {
        let s = Status {
            phase: Phase::Running,
            elapsed_s: 42.4,
            imu_hz: 199.6,
            radar_hz: 10.24,
            scan_age_ms: Some(31.2),
            doppler_pct: Some(98.0),
            distance_pct: Some(61.0),
            clock: Some((-1.23, ClockSource::Timesync)),
            warnings: 3,
            last_warning: Some("data port /dev/ttyACM1: broken pipe; reopening".into()),
        };
        assert_eq!(
            s.line(200),
            "running 42 s | IMU 200 Hz | radar 10.2 Hz, 31 ms behind | Doppler 98 % | trails 61 % | clock timesync -1.2 ms | warnings 3: data port /dev/ttyACM1: broken pipe; reopening"
        );
        assert_eq!(s.line(40).chars().count(), 40);
        let waiting = Status { phase: Phase::WaitingForImu, warnings: 0, doppler_pct: None, ..s };
        assert!(waiting.line(200).starts_with("waiting for IMU 42 s | IMU 200 Hz"));
    }

    #[test]
    fn windows_trim_and_summarise() {
        let mut w = Window::default();
        for k in 0..10 {
            w.push(k * 100, k as f64);
        }
        w.trim(1000, 450);
        assert_eq!(w.len(), 4, "600..900 are within 450 of 1000");
        assert_eq!(w.mean(), Some(7.5));
        assert_eq!(w.median(), Some(8.0));
    }
}
