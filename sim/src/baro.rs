//! The simulated barometer: static pressure from the true height of the IMU through the
//! standard atmosphere (p_ref at world z = 0), with the errors of a MEMS barometer of the
//! MS5611 / BMP388 class expressed as height equivalents: a constant offset, a slow
//! random-walk drift, white noise, and occasional gusts (short pressure transients, as from a
//! door, a draught or the drone's own downwash).

use super::error::{Section, SimConfigError};
use super::rng::{item_seed, SimRng};
use sensors::baro::{height_per_pa, pressure_pa, SEA_LEVEL_PA};
use sensors::trajectory::{sample_times, Trajectory};
use sensors::{BaroSample, Time};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The barometer's settings (`[baro]`). Errors are in metres of equivalent height, turned
/// into pressure at the reference's sensitivity (about 12 Pa per metre near sea level).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BaroConfig {
    /// Simulate a barometer (baro.csv, FluidPressure in bags).
    pub enabled: bool,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Pressure at world z = 0, Pa (the standard atmosphere's p_ref).
    pub reference_pa: f64,
    /// Constant pressure offset, as the height error it causes, m (positive: reads high).
    pub offset_m: f64,
    /// White noise per sample, 1 sigma, m.
    pub white_noise_m: f64,
    /// Random-walk drift, m/sqrt(s): 0.013 is 0.1 m (1 sigma) after a minute.
    pub drift_m_per_sqrt_s: f64,
    /// Mean number of gusts per minute (Poisson); 0 turns them off.
    pub gusts_per_minute: f64,
    /// Peak height error of a gust, m: uniform in [min, max], either sign.
    pub gust_amplitude_m: [f64; 2],
    /// Length of a gust (a raised-cosine bump), s.
    pub gust_duration_s: f64,
    /// Ideal readings: no offset, drift, noise or gusts.
    pub noise_free: bool,
}

impl Default for BaroConfig {
    fn default() -> Self {
        BaroConfig {
            enabled: true,
            rate_hz: 50.0,
            reference_pa: SEA_LEVEL_PA,
            offset_m: 3.0,
            white_noise_m: 0.1,
            drift_m_per_sqrt_s: 0.013,
            gusts_per_minute: 3.0,
            gust_amplitude_m: [0.5, 2.0],
            gust_duration_s: 1.5,
            noise_free: false,
        }
    }
}

impl BaroConfig {
    /// Checks every setting; the error names the first bad one.
    pub fn validate(&self) -> Result<(), SimConfigError> {
        let s = Section("baro");
        let r = self.rate_hz;
        s.check(r.is_finite() && r > 0.0 && r <= 1000.0, "rate_hz", "in (0, 1000]", r)?;
        let p = self.reference_pa;
        s.check(p.is_finite() && (10_000.0..=200_000.0).contains(&p), "reference_pa", "in [10000, 200000] Pa", p)?;
        let o = self.offset_m;
        s.check(o.is_finite() && o.abs() <= 1000.0, "offset_m", "within +-1000 m", o)?;
        let non_negative = |x: f64| x.is_finite() && x >= 0.0;
        for (name, x) in [
            ("white_noise_m", self.white_noise_m),
            ("drift_m_per_sqrt_s", self.drift_m_per_sqrt_s),
            ("gusts_per_minute", self.gusts_per_minute),
        ] {
            s.check(non_negative(x), name, "non-negative", x)?;
        }
        let [lo, hi] = self.gust_amplitude_m;
        let ordered = non_negative(lo) && non_negative(hi) && lo <= hi;
        s.check_interval(ordered, "gust_amplitude_m", "[min, max] with 0 <= min <= max", [lo, hi])?;
        let d = self.gust_duration_s;
        s.check(d.is_finite() && d > 0.0, "gust_duration_s", "positive", d)
    }
}

/// One gust: its start (s into the flight) and peak height error (m).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Gust {
    start_s: f64,
    peak_m: f64,
}

/// Poisson arrivals over `duration_s`, from their own generator.
fn gusts(cfg: &BaroConfig, duration_s: f64, rng: &mut SimRng) -> Vec<Gust> {
    let rate_per_s = cfg.gusts_per_minute / 60.0;
    let mut out = Vec::new();
    if rate_per_s <= 0.0 {
        return out;
    }
    let mut t = 0.0;
    loop {
        t += -rng.uniform().ln() / rate_per_s;
        if t > duration_s {
            return out;
        }
        let magnitude = rng.uniform_in(cfg.gust_amplitude_m[0], cfg.gust_amplitude_m[1]);
        let sign = if rng.chance(0.5) { 1.0 } else { -1.0 };
        out.push(Gust { start_s: t, peak_m: sign * magnitude });
    }
}

/// The summed height error of the gusts at `s`.
fn gust_error_m(gusts: &[Gust], duration_s: f64, s: f64) -> f64 {
    gusts
        .iter()
        .filter(|g| s >= g.start_s && s < g.start_s + duration_s)
        .map(|g| g.peak_m * 0.5 * (1.0 - (2.0 * PI * (s - g.start_s) / duration_s).cos()))
        .sum()
}

/// The barometer's samples over the flight `traj` from its time 0 (stamped `start`).
/// `seed` is the barometer's stream: gusts and noise draw from separate items of it.
pub fn simulate_baro<T: Trajectory + ?Sized>(
    traj: &T,
    start: Time,
    duration_s: f64,
    cfg: &BaroConfig,
    seed: u64,
) -> Vec<BaroSample> {
    if !cfg.enabled {
        return Vec::new();
    }
    let gusts = if cfg.noise_free { Vec::new() } else { gusts(cfg, duration_s, &mut SimRng::new(item_seed(seed, 0))) };
    let mut rng = SimRng::new(item_seed(seed, 1));
    let pa_per_m = 1.0 / height_per_pa(cfg.reference_pa, cfg.reference_pa);
    let step = (1.0 / cfg.rate_hz).sqrt() * cfg.drift_m_per_sqrt_s;
    let mut drift_m = 0.0;
    let mut out = Vec::new();
    for (t, s) in sample_times(start, cfg.rate_hz, duration_s) {
        let p_true = pressure_pa(traj.kinematics(s).p.z, cfg.reference_pa);
        let error_m = if cfg.noise_free {
            0.0
        } else {
            let white = rng.normal() * cfg.white_noise_m;
            let e = cfg.offset_m + drift_m + white + gust_error_m(&gusts, cfg.gust_duration_s, s);
            drift_m += rng.normal() * step;
            e
        };
        out.push(BaroSample { t, pressure_pa: p_true + error_m * pa_per_m });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use sensors::baro::height_m;
    use sensors::trajectory::Stationary;

    fn heights(cfg: &BaroConfig, duration_s: f64, seed: u64) -> Vec<f64> {
        let traj = Stationary::new(nalgebra::Vector3::new(0.0, 0.0, 1.5), nalgebra::UnitQuaternion::identity());
        let b = simulate_baro(&traj, Time(0), duration_s, cfg, seed);
        b.iter().map(|s| height_m(s.pressure_pa, cfg.reference_pa)).collect()
    }

    #[test]
    fn noise_free_is_the_true_height() {
        let cfg = BaroConfig { noise_free: true, ..Default::default() };
        let h = heights(&cfg, 2.0, 1);
        assert_eq!(h.len(), 101);
        assert!(h.iter().all(|h| (h - 1.5).abs() < 1e-6), "{:?}", &h[..3]);
    }

    #[test]
    fn offset_noise_and_gusts_have_their_sizes() {
        let quiet = BaroConfig { gusts_per_minute: 0.0, drift_m_per_sqrt_s: 0.0, ..Default::default() };
        let h = heights(&quiet, 60.0, 3);
        let mean = h.iter().sum::<f64>() / h.len() as f64;
        let sd = (h.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / h.len() as f64).sqrt();
        // Offset 3 m at 1.5 m; the height-equivalent offset holds to the curvature's 1e-4.
        assert!((mean - 4.5).abs() < 0.01, "{mean}");
        assert!((sd - 0.1).abs() < 0.005, "{sd}");
        let gusty = BaroConfig { white_noise_m: 0.0, drift_m_per_sqrt_s: 0.0, gusts_per_minute: 6.0, ..quiet };
        let calm = heights(&BaroConfig { gusts_per_minute: 0.0, ..gusty.clone() }, 600.0, 3);
        let g: Vec<f64> = heights(&gusty, 600.0, 3).iter().zip(&calm).map(|(h, c)| h - c).collect();
        let peak = g.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let share = g.iter().filter(|x| x.abs() > 1e-9).count() as f64 / g.len() as f64;
        assert!((0.5..=4.0).contains(&peak), "{peak}");
        // 6 per minute of 1.5 s each: about 15 % of the time.
        assert!((0.08..0.22).contains(&share), "{share}");
    }

    #[test]
    fn the_drift_is_a_random_walk_of_the_set_size() {
        let cfg = BaroConfig { white_noise_m: 0.0, gusts_per_minute: 0.0, offset_m: 0.0, ..Default::default() };
        // Over many seeds, the drift after 60 s has a spread of about 0.1 m.
        let ends: Vec<f64> = (0..200).map(|seed| heights(&cfg, 60.0, seed).last().unwrap() - 1.5).collect();
        let sd = (ends.iter().map(|x| x * x).sum::<f64>() / ends.len() as f64).sqrt();
        assert!((0.08..0.12).contains(&sd), "{sd}");
    }

    #[test]
    fn disabled_writes_nothing_and_bad_settings_are_errors() {
        assert!(heights(&BaroConfig { enabled: false, ..Default::default() }, 1.0, 1).is_empty());
        assert!(BaroConfig { rate_hz: 0.0, ..Default::default() }.validate().is_err());
        assert!(BaroConfig { gust_amplitude_m: [2.0, 1.0], ..Default::default() }.validate().is_err());
        assert!(BaroConfig { white_noise_m: f64::NAN, ..Default::default() }.validate().is_err());
        assert!(BaroConfig::default().validate().is_ok());
    }
}
