//! Faults as on real hardware: radar scans dropped at random and in bursts (a USB or
//! driver hiccup), IMU sample intervals that jitter, and scans that reach the estimator
//! late (processing and transport delay), now and then very late.

use super::error::FlyConfigError;
use rio_sim::error::Section;
use rio_sim::rng::SimRng;
use serde::{Deserialize, Serialize};

/// Fault settings; [`FaultConfig::none`] turns every fault off.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FaultConfig {
    /// Share of scans dropped independently at random, in [0, 1).
    pub drop_rate: f64,
    /// Bursts of consecutive drops per second of flight (Poisson).
    pub burst_rate_hz: f64,
    /// Length of a burst, uniform in [min, max], s.
    pub burst_duration_s: [f64; 2],
    /// Standard deviation of the IMU sample interval, as a share of the nominal interval
    /// (clipped to +-3 sigma, at most +-45 %): the samples stay in order.
    pub imu_jitter: f64,
    /// Delay from a scan's time stamp to its delivery to the estimator, uniform in
    /// [min, max], s.
    pub scan_delay_s: [f64; 2],
    /// Probability that a scan is delayed by `spike_delay_s` on top (a processing stall).
    pub delay_spike_probability: f64,
    pub spike_delay_s: f64,
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig {
            drop_rate: 0.1,
            burst_rate_hz: 1.0 / 30.0,
            burst_duration_s: [0.3, 1.0],
            imu_jitter: 0.1,
            scan_delay_s: [0.01, 0.06],
            delay_spike_probability: 0.01,
            spike_delay_s: 0.2,
        }
    }
}

impl FaultConfig {
    /// No faults: every scan delivered at once, the IMU on its nominal grid.
    pub fn none() -> Self {
        FaultConfig {
            drop_rate: 0.0,
            burst_rate_hz: 0.0,
            burst_duration_s: [0.0, 0.0],
            imu_jitter: 0.0,
            scan_delay_s: [0.0, 0.0],
            delay_spike_probability: 0.0,
            spike_delay_s: 0.0,
        }
    }

    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), FlyConfigError> {
        let s = Section("faults");
        s.check((0.0..1.0).contains(&self.drop_rate), "drop_rate", "in [0, 1)", self.drop_rate)?;
        let b = self.burst_rate_hz;
        s.check((0.0..=10.0).contains(&b), "burst_rate_hz", "in [0, 10]", b)?;
        let ordered = |r: [f64; 2], max: f64| r[0].is_finite() && r[0] >= 0.0 && r[1] >= r[0] && r[1] <= max;
        let d = self.burst_duration_s;
        s.check_interval(ordered(d, 60.0), "burst_duration_s", "[min, max] with 0 <= min <= max <= 60", d)?;
        let d = self.scan_delay_s;
        s.check_interval(ordered(d, 10.0), "scan_delay_s", "[min, max] with 0 <= min <= max <= 10", d)?;
        let j = self.imu_jitter;
        s.check((0.0..=0.15).contains(&j), "imu_jitter", "in [0, 0.15] (a share of the IMU interval)", j)?;
        let p = self.delay_spike_probability;
        s.check((0.0..=1.0).contains(&p), "delay_spike_probability", "in [0, 1]", p)?;
        let d = self.spike_delay_s;
        s.check(d.is_finite() && (0.0..=10.0).contains(&d), "spike_delay_s", "in [0, 10]", d)?;
        Ok(())
    }
}

/// What happens to one scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ScanFate {
    /// Dropped on its own.
    DroppedRandom,
    /// Dropped inside a burst.
    DroppedBurst,
    /// Delivered this many seconds after its time stamp.
    Delivered { delay_s: f64 },
}

/// Draws the faults, from its own seeded stream (deterministic per seed).
#[derive(Clone, Debug)]
pub struct FaultInjector {
    cfg: FaultConfig,
    rng: SimRng,
    /// A burst lasts until this time, s.
    burst_until: f64,
}

impl FaultInjector {
    pub fn new(cfg: FaultConfig, seed: u64) -> Self {
        FaultInjector { cfg, rng: SimRng::new(seed), burst_until: f64::NEG_INFINITY }
    }

    /// The fate of the scan at `t` (s); scans come at `rate_hz`. Call once per scan, in order.
    pub fn scan(&mut self, t: f64, rate_hz: f64) -> ScanFate {
        let c = &self.cfg;
        if t >= self.burst_until && c.burst_rate_hz > 0.0 && self.rng.chance(c.burst_rate_hz / rate_hz) {
            self.burst_until = t + self.rng.uniform_in(c.burst_duration_s[0], c.burst_duration_s[1]);
        }
        // Draw every number on every scan so one setting does not shift the others' draws.
        let random_drop = self.rng.chance(c.drop_rate);
        let delay = self.rng.uniform_in(c.scan_delay_s[0], c.scan_delay_s[1]);
        let spike = self.rng.chance(c.delay_spike_probability);
        if t < self.burst_until {
            ScanFate::DroppedBurst
        } else if random_drop {
            ScanFate::DroppedRandom
        } else {
            ScanFate::Delivered { delay_s: delay + if spike { c.spike_delay_s } else { 0.0 } }
        }
    }

    /// The interval to the next IMU sample, s, around `nominal_s`.
    pub fn imu_interval(&mut self, nominal_s: f64) -> f64 {
        let j = self.cfg.imu_jitter;
        if j == 0.0 {
            return nominal_s;
        }
        let share = (j * self.rng.normal()).clamp(-3.0 * j, 3.0 * j).clamp(-0.45, 0.45);
        nominal_s * (1.0 + share)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drop_shares_delays_and_jitter_match_the_settings() {
        let cfg = FaultConfig { burst_rate_hz: 0.0, ..FaultConfig::default() };
        let mut f = FaultInjector::new(cfg.clone(), 7);
        let n = 20_000;
        let fates: Vec<ScanFate> = (0..n).map(|k| f.scan(k as f64 / 15.0, 15.0)).collect();
        let dropped = fates.iter().filter(|x| matches!(x, ScanFate::DroppedRandom)).count();
        assert!((dropped as f64 / n as f64 - 0.1).abs() < 0.01, "{dropped} dropped");
        for x in &fates {
            if let ScanFate::Delivered { delay_s } = x {
                assert!(*delay_s >= 0.01 && *delay_s <= 0.06 + cfg.spike_delay_s + 1e-12);
            }
        }
        let iv: Vec<f64> = (0..n).map(|_| f.imu_interval(0.005)).collect();
        let mean = iv.iter().sum::<f64>() / n as f64;
        let sd = (iv.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        assert!((mean - 0.005).abs() < 2e-5 && (sd / 0.005 - 0.1).abs() < 0.01, "mean {mean}, sd {sd}");
        assert!(iv.iter().all(|x| *x >= 0.0035 - 1e-12 && *x <= 0.0065 + 1e-12));
    }

    #[test]
    fn bursts_drop_consecutive_scans() {
        let cfg = FaultConfig { drop_rate: 0.0, burst_rate_hz: 0.2, ..FaultConfig::default() };
        let mut f = FaultInjector::new(cfg, 3);
        let fates: Vec<bool> =
            (0..15 * 600).map(|k| matches!(f.scan(k as f64 / 15.0, 15.0), ScanFate::DroppedBurst)).collect();
        let share = fates.iter().filter(|x| **x).count() as f64 / fates.len() as f64;
        // 0.2 bursts/s of 0.65 s mean: about 12 % of the time (a little less: no burst starts inside one).
        assert!((0.07..0.16).contains(&share), "burst share {share}");
        let runs = fates.windows(2).filter(|w| w[0] && !w[1]).count();
        assert!(runs > 50, "{runs} bursts");
        let none = FaultConfig::none();
        none.validate().unwrap();
        let mut f = FaultInjector::new(none, 1);
        assert!(matches!(f.scan(1.0, 15.0), ScanFate::Delivered { delay_s } if delay_s == 0.0));
        assert!(FaultConfig { drop_rate: 1.0, ..FaultConfig::default() }.validate().is_err());
        assert!(FaultConfig { scan_delay_s: [0.1, 0.05], ..FaultConfig::default() }.validate().is_err());
    }
}
