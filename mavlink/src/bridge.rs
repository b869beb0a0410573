//! Estimates to MAVLink packets: ODOMETRY at most at the send rate (recording time), a
//! HEARTBEAT every second of recording time (and with the first estimate), paced to the
//! recording's speed or as fast as the estimator runs.

use super::convert::{to_odometry, MavFrameChoice};
use super::framing::Framer;
use super::messages::{Heartbeat, MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY};
use super::udp::PacketSink;
use eskf::Time;
use nalgebra::Vector3;
use rio::Estimate;
use sensors::Record;
use std::time::{Duration, Instant};

/// How fast the packets go out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Pace {
    /// At the recording's speed: a packet for time t leaves t − t₀ after the first one.
    #[default]
    Realtime,
    /// As fast as the estimator produces estimates.
    Fast,
}

/// Highest accepted send rate, Hz.
pub const MAX_RATE_HZ: f64 = 10_000.0;
/// Default ODOMETRY rate, Hz (PX4 and ArduPilot fuse external vision at 30-50 Hz or less).
pub const DEFAULT_RATE_HZ: f64 = 50.0;
/// Recording time between heartbeats.
const HEARTBEAT_PERIOD: Time = Time(1_000_000_000);

/// Why a bridge cannot be made.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum BridgeError {
    /// A send rate outside (0, [`MAX_RATE_HZ`]] Hz.
    #[error("the MAVLink send rate {rate_hz} Hz is not in (0, {MAX_RATE_HZ}]")]
    Rate {
        /// The rate asked for, Hz.
        rate_hz: f64,
    },
}

/// The bridge's settings.
#[derive(Clone, Copy, Debug)]
pub struct BridgeConfig {
    /// Most ODOMETRY messages per second of recording time.
    pub rate_hz: f64,
    pub pace: Pace,
    pub frame: MavFrameChoice,
    /// MAVLink system id: the vehicle's (companion computers share it), usually 1.
    pub system_id: u8,
    pub component_id: u8,
}

impl Default for BridgeConfig {
    fn default() -> Self {
        BridgeConfig {
            rate_hz: DEFAULT_RATE_HZ,
            pace: Pace::Realtime,
            frame: MavFrameChoice::LocalFrd,
            system_id: 1,
            component_id: MAV_COMP_ID_VISUAL_INERTIAL_ODOMETRY,
        }
    }
}

/// What was sent.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BridgeStats {
    pub odometry: usize,
    pub heartbeats: usize,
    /// Bytes of every packet sent (ODOMETRY and HEARTBEAT).
    pub bytes: usize,
    pub odometry_bytes: usize,
    /// Recording times of the first and last ODOMETRY.
    pub first: Option<Time>,
    pub last: Option<Time>,
    pub send_errors: usize,
    pub first_error: Option<String>,
}

impl BridgeStats {
    /// ODOMETRY messages per second of recording time.
    pub fn rate_hz(&self) -> Option<f64> {
        let (a, b) = (self.first?, self.last?);
        let span = b.seconds_since(a);
        (self.odometry > 1 && span > 0.0).then(|| (self.odometry - 1) as f64 / span)
    }
}

/// Wall-clock pacing against recording time.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pacer {
    origin: Option<(Time, Instant)>,
}

impl Pacer {
    /// How long to wait before sending the packet of recording time `t`, at wall time `now`.
    pub fn delay(&mut self, t: Time, now: Instant) -> Duration {
        let (t0, wall0) = *self.origin.get_or_insert((t, now));
        let due = wall0 + Duration::from_secs_f64(t.seconds_since(t0).max(0.0));
        due.saturating_duration_since(now)
    }
}

/// Sends estimates through a [`PacketSink`].
pub struct Bridge<S: PacketSink> {
    sink: S,
    framer: Framer,
    config: BridgeConfig,
    period: Time,
    next_due: Option<Time>,
    next_heartbeat: Option<Time>,
    pacer: Pacer,
    stats: BridgeStats,
}

impl<S: PacketSink> Bridge<S> {
    /// A bridge writing to `sink`; an error for a rate outside (0, 10000] Hz.
    pub fn new(sink: S, config: BridgeConfig) -> Result<Self, BridgeError> {
        if !(config.rate_hz.is_finite() && config.rate_hz > 0.0 && config.rate_hz <= MAX_RATE_HZ) {
            return Err(BridgeError::Rate { rate_hz: config.rate_hz });
        }
        Ok(Bridge {
            sink,
            framer: Framer::new(config.system_id, config.component_id),
            config,
            period: Time((1e9 / config.rate_hz).round() as i64),
            next_due: None,
            next_heartbeat: None,
            pacer: Pacer::default(),
            stats: BridgeStats::default(),
        })
    }

    /// Handles one estimate: sends its ODOMETRY if the rate limit allows, and a HEARTBEAT when
    /// one is due. `gyro` is the gyroscope sample at the estimate's time (for the angular
    /// rates). Send errors are counted, not returned: a lost datagram must not stop the run.
    pub fn on_estimate(&mut self, e: &Estimate, gyro: Option<Vector3<f64>>) {
        if !self.take_slot(e.t) {
            return;
        }
        if self.config.pace == Pace::Realtime {
            let wait = self.pacer.delay(e.t, Instant::now());
            if !wait.is_zero() {
                std::thread::sleep(wait);
            }
        }
        if self.next_heartbeat.is_none_or(|h| e.t >= h) {
            let packet = self.framer.frame(&Heartbeat::onboard_controller());
            self.send(&packet);
            self.stats.heartbeats += 1;
            let next = after(self.next_heartbeat.unwrap_or(e.t), HEARTBEAT_PERIOD);
            self.next_heartbeat = Some(if next <= e.t { after(e.t, HEARTBEAT_PERIOD) } else { next });
        }
        let packet = self.framer.frame(&to_odometry(e, gyro, self.config.frame));
        self.send(&packet);
        self.stats.odometry += 1;
        self.stats.odometry_bytes += packet.len();
        self.stats.first.get_or_insert(e.t);
        self.stats.last = Some(e.t);
    }

    /// Whether an ODOMETRY may go out at `t`: the slots are `period` apart in recording time,
    /// so jittered IMU stamps keep the average rate; after a gap the schedule restarts.
    fn take_slot(&mut self, t: Time) -> bool {
        if self.next_due.is_some_and(|due| t < due) {
            return false;
        }
        let next = after(self.next_due.unwrap_or(t), self.period);
        self.next_due = Some(if next <= t { after(t, self.period) } else { next });
        true
    }

    fn send(&mut self, packet: &[u8]) {
        self.stats.bytes += packet.len();
        if let Err(err) = self.sink.send_packet(packet) {
            self.stats.send_errors += 1;
            self.stats.first_error.get_or_insert_with(|| err.to_string());
        }
    }

    pub fn stats(&self) -> &BridgeStats {
        &self.stats
    }

    pub fn into_sink(self) -> S {
        self.sink
    }

    pub fn sink(&self) -> &S {
        &self.sink
    }
}

fn after(t: Time, dt: Time) -> Time {
    Time(t.0.saturating_add(dt.0))
}

/// Finds the gyroscope sample of each estimate in the (time-ordered) records; estimates are
/// made at IMU sample times, in order, so one forward pass serves the whole run.
pub struct GyroCursor<'a> {
    records: &'a [Record],
    next: usize,
}

impl<'a> GyroCursor<'a> {
    pub fn new(records: &'a [Record]) -> Self {
        GyroCursor { records, next: 0 }
    }

    /// The gyro reading of the IMU sample stamped exactly `t`, if there is one at or after
    /// the cursor.
    pub fn gyro_at(&mut self, t: Time) -> Option<Vector3<f64>> {
        while let Some(r) = self.records.get(self.next) {
            match r {
                Record::Imu(s) if s.t == t => return Some(s.gyro),
                Record::Imu(s) if s.t > t => return None,
                _ => self.next += 1,
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensors::imu::ImuState;
    use sensors::PoseCovariance;
    use sensors::{Extrinsics, ImuSample};

    fn estimate(t_ms: i64) -> Estimate {
        Estimate {
            t: Time(t_ms * 1_000_000),
            state: ImuState {
                p: Default::default(),
                q: Default::default(),
                v: Default::default(),
                b_a: Default::default(),
                b_g: Default::default(),
            },
            covariance: PoseCovariance::from_sigmas([0.0; 3], [0.0; 3]),
            imu_variance: [0.0; 15],
            extrinsics: Extrinsics::default(),
        }
    }

    fn fast(rate_hz: f64) -> Bridge<Vec<Vec<u8>>> {
        Bridge::new(Vec::new(), BridgeConfig { rate_hz, pace: Pace::Fast, ..BridgeConfig::default() }).expect("rate")
    }

    #[test]
    fn rate_limit_keeps_every_fourth_200_hz_sample_at_50_hz() {
        let mut b = fast(50.0);
        // 200 Hz with ±0.4 ms jitter for 2 s.
        for k in 0..400 {
            let jitter = [0, 400_000, -300_000, 100_000][k % 4];
            let mut e = estimate(0);
            e.t = Time(k as i64 * 5_000_000 + jitter);
            b.on_estimate(&e, None);
        }
        let s = b.stats().clone();
        assert_eq!(s.odometry, 100);
        assert_eq!(s.heartbeats, 2, "at 0 s and 1 s of recording time");
        let packets = b.into_sink();
        let ids: Vec<u32> = packets.iter().map(|p| u32::from_le_bytes([p[7], p[8], p[9], 0])).collect();
        assert_eq!(ids.iter().filter(|&&i| i == 331).count(), 100);
        assert_eq!(ids[0], 0, "the heartbeat comes first");
        // Sequence numbers count every packet.
        let seqs: Vec<u8> = packets.iter().map(|p| p[4]).collect();
        assert!(seqs.iter().enumerate().all(|(i, &s)| s == i as u8));
        assert_eq!(s.bytes, packets.iter().map(Vec::len).sum::<usize>());
    }

    #[test]
    fn rate_above_imu_rate_sends_everything_and_gaps_restart_the_schedule() {
        let mut b = fast(1000.0);
        for k in 0..10 {
            b.on_estimate(&estimate(k * 5), None);
        }
        assert_eq!(b.stats().odometry, 10);
        let mut b = fast(10.0);
        for t in [0, 50, 100, 1000, 1050, 1100] {
            b.on_estimate(&estimate(t), None);
        }
        assert_eq!(b.stats().odometry, 4, "0, 100, 1000, 1100: after the gap the slots restart at 1000");
    }

    #[test]
    fn bad_rates_are_errors() {
        for r in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e5] {
            let b = Bridge::new(Vec::<Vec<u8>>::new(), BridgeConfig { rate_hz: r, ..BridgeConfig::default() });
            assert!(matches!(b, Err(BridgeError::Rate { rate_hz }) if rate_hz.to_bits() == r.to_bits()));
        }
    }

    #[test]
    fn pacer_delays_by_recording_time() {
        let mut p = Pacer::default();
        let t0 = Instant::now();
        assert_eq!(p.delay(Time(5_000_000_000), t0), Duration::ZERO);
        assert_eq!(p.delay(Time(5_500_000_000), t0), Duration::from_millis(500));
        assert_eq!(p.delay(Time(5_500_000_000), t0 + Duration::from_millis(200)), Duration::from_millis(300));
        assert_eq!(p.delay(Time(6_000_000_000), t0 + Duration::from_secs(3)), Duration::ZERO, "late: no wait");
    }

    #[test]
    fn gyro_cursor_matches_stamps() {
        let imu = |t: i64, w: f64| {
            Record::Imu(ImuSample { t: Time(t), accel: Default::default(), gyro: Vector3::new(w, 0.0, 0.0) })
        };
        let records = vec![imu(0, 0.0), imu(5, 0.5), imu(10, 1.0), imu(15, 1.5)];
        let mut c = GyroCursor::new(&records);
        assert_eq!(c.gyro_at(Time(5)).map(|w| w.x), Some(0.5));
        assert_eq!(c.gyro_at(Time(7)), None);
        assert_eq!(c.gyro_at(Time(15)).map(|w| w.x), Some(1.5));
        assert_eq!(c.gyro_at(Time(20)), None);
    }
}
