//! Detection of the rest period at the start of a recording, on sub-window
//! statistics scaled to the noise measured in the data (docs/imu.md, "Rest detection").

mod error;
mod level;
mod shift;
mod windows;

pub use error::{InitError, StretchEnd};
pub use windows::RestSensor;

use super::noise::ImuNoise;
use crate::data::ImuSample;
use eskf::Time;
use level::LevelTest;
use serde::{Deserialize, Serialize};
use shift::{SensorLimits, Shift, ShiftTest};
use windows::Windows;

/// Settings of the rest detector.
///
/// The stream is cut into sub-windows of `window_s`. A *stationary stretch* is a
/// run of windows in which no split into a before and an after part shows a
/// shift of the mean specific force or of the mean angular rate beyond what the
/// within-window scatter allows (a two-sample chi-squared test at `shift_chi2`,
/// scatter measured in the data and floored at the configured white noise), nor
/// beyond the absolute floors `accel_shift_floor`, `gyro_shift_floor`. Vibration
/// raises the scatter, motion moves the means. A stationary stretch is a rest
/// when it is level: | |mean f| - g | <= `accel_allowance` + k sigma and
/// |mean w| <= `gyro_allowance` + k sqrt(3) sigma, sigma the white noise of the
/// mean, k = `sigma_factor`. The rest period is the first level stationary
/// stretch spanning `min_duration_s`; it ends `end_guard_s` before the motion
/// that ends it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RestDetector {
    /// Minimum span of a rest period, s.
    pub min_duration_s: f64,
    /// Sub-window length, s: short enough to place the end of rest, long enough
    /// (20 samples at 200 Hz) to measure the scatter within it.
    pub window_s: f64,
    /// Threshold of the shift statistic (chi-squared, 3 dof: 25 has p = 1.5e-5 for
    /// one split; measured false breaks in docs/imu.md).
    pub shift_chi2: f64,
    /// Smallest shift of the mean specific force that is motion, m/s^2: for what white
    /// noise does not model (slowly correlated vibration, bias drift, the airframe
    /// settling), and for noise-free data. 0.05 is 5 mrad of tilt, half the tilt
    /// uncertainty a rest leaves (`RestInitConfig::accel_bias_sigma` / g).
    pub accel_shift_floor: f64,
    /// Smallest shift of the mean angular rate that is motion, rad/s (0.3 deg/s).
    pub gyro_shift_floor: f64,
    /// Allowed | |mean f| - g | beyond the noise, m/s^2: an accelerometer bias (30 mg).
    pub accel_allowance: f64,
    /// Allowed |mean w| beyond the noise, rad/s: a gyro bias (1.7 deg/s).
    pub gyro_allowance: f64,
    /// k: how many white-noise sigmas of the stretch mean the level test allows
    /// besides (per axis; k sqrt(3) for the norm of the rate).
    pub sigma_factor: f64,
    /// Cut from the end of a rest that motion ends, s (rounded up to whole windows):
    /// the first window that moved is placed to about a window, and a smooth
    /// take-off moves before the test resolves it.
    pub end_guard_s: f64,
}

impl Default for RestDetector {
    fn default() -> Self {
        RestDetector {
            min_duration_s: 1.0,
            window_s: 0.1,
            shift_chi2: 25.0,
            accel_shift_floor: 0.05,
            gyro_shift_floor: 0.005,
            accel_allowance: 0.3,
            gyro_allowance: 0.03,
            sigma_factor: 3.0,
            end_guard_s: 0.1,
        }
    }
}

/// A detected rest period: samples `first..=last` of the input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RestPeriod {
    pub first: usize,
    pub last: usize,
    pub start: Time,
    pub end: Time,
}

/// A stationary stretch that was not a rest: how long, from when, and why.
#[derive(Clone, Copy, Debug)]
struct Rejected {
    windows: usize,
    span_s: f64,
    from_s: f64,
    ended: StretchEnd,
}

/// One detection over one stream.
struct Search<'a> {
    samples: &'a [ImuSample],
    windows: Windows,
    shift: ShiftTest,
    level: LevelTest,
    guard_windows: usize,
    min_duration_s: f64,
    longest: Option<Rejected>,
}

impl RestDetector {
    /// Finds the first rest period in `samples`. `noise` is the floor of the noise
    /// measured in the data; the rate is the stream's mean rate.
    pub fn detect(&self, samples: &[ImuSample], noise: &ImuNoise) -> Result<RestPeriod, InitError> {
        self.validate()?;
        let n = samples.len();
        if n < 2 {
            return Err(InitError::TooFewSamples(n));
        }
        if let Some(i) = samples.windows(2).position(|w| w[1].t <= w[0].t) {
            return Err(InitError::UnorderedSamples(i + 1));
        }
        let rate = (n - 1) as f64 / samples[n - 1].t.seconds_since(samples[0].t);
        self.search(samples, noise, rate).run()
    }

    fn search<'a>(&self, samples: &'a [ImuSample], noise: &ImuNoise, rate: f64) -> Search<'a> {
        let window_len = ((self.window_s * rate).round() as usize).max(2);
        let window_period = window_len as f64 / rate;
        let accel_variance_floor = noise.accel_sample_sigma(rate).powi(2);
        let gyro_variance_floor = noise.gyro_sample_sigma(rate).powi(2);
        Search {
            samples,
            windows: Windows::new(samples, window_len),
            shift: ShiftTest {
                chi2: self.shift_chi2,
                accel: SensorLimits { variance_floor: accel_variance_floor, shift_floor: self.accel_shift_floor },
                gyro: SensorLimits { variance_floor: gyro_variance_floor, shift_floor: self.gyro_shift_floor },
            },
            level: LevelTest {
                accel_allowance: self.accel_allowance,
                gyro_allowance: self.gyro_allowance,
                sigmas: self.sigma_factor,
                accel_variance_floor,
                gyro_variance_floor,
            },
            guard_windows: (self.end_guard_s / window_period - 1e-9).ceil().max(0.0) as usize,
            min_duration_s: self.min_duration_s,
            longest: None,
        }
    }

    fn validate(&self) -> Result<(), InitError> {
        let non_negative = [
            self.min_duration_s,
            self.accel_shift_floor,
            self.gyro_shift_floor,
            self.accel_allowance,
            self.gyro_allowance,
            self.sigma_factor,
            self.end_guard_s,
        ];
        if !non_negative.iter().all(|x| x.is_finite() && *x >= 0.0) {
            return Err(InitError::InvalidSettings("durations, floors, allowances and sigma_factor must be >= 0"));
        }
        if !(self.window_s.is_finite() && self.window_s > 0.0 && self.shift_chi2.is_finite() && self.shift_chi2 > 0.0) {
            return Err(InitError::InvalidSettings("window_s and shift_chi2 must be > 0"));
        }
        Ok(())
    }
}

impl Search<'_> {
    /// Grows a stretch window by window; at the first motion, closes it and starts
    /// the next one at the motion.
    fn run(mut self) -> Result<RestPeriod, InitError> {
        let (mut s, mut e) = (0, 1);
        while e <= self.windows.count() {
            match self.shift.earliest(&self.windows, s, e) {
                Some(shift) => {
                    if let Some(rest) = self.close(s, shift.at, self.moved(&shift)) {
                        return Ok(rest);
                    }
                    s = shift.at;
                }
                None => e += 1,
            }
        }
        let count = self.windows.count();
        self.close(s, count, StretchEnd::EndOfData).ok_or_else(|| self.no_rest())
    }

    fn moved(&self, shift: &Shift) -> StretchEnd {
        StretchEnd::Moved {
            sensor: shift.sensor,
            moved_by: shift.moved_by,
            within_s: shift.after_samples * self.period(),
            allowed: shift.allowed,
        }
    }

    /// The rest in the stationary windows `a..still`, which end as `ended` says,
    /// if there is one: windows `a..b`, `b` = `still` less the guard if motion ended
    /// them. Else remembers the stretch if it is the longest.
    fn close(&mut self, a: usize, still: usize, ended: StretchEnd) -> Option<RestPeriod> {
        let b = match ended {
            StretchEnd::Moved { .. } => still.saturating_sub(self.guard_windows).max(a),
            _ => still,
        };
        // Too short: what ended it is the reason; long enough: only the level can fail.
        let mut ended = ended;
        if b > a && self.duration(a, b) >= self.min_duration_s {
            match self.level.check(&self.windows.span(a, b)) {
                Ok(()) => return Some(self.rest(a, b)),
                Err(not_level) => ended = not_level,
            }
        }
        // Counted in windows, the first of equals kept (the last window may hold a
        // sample more than the others).
        if self.longest.is_none_or(|l| still - a > l.windows) {
            let from_s = self.samples[self.windows.first_sample(a)].t.seconds_since(self.samples[0].t);
            self.longest = Some(Rejected { windows: still - a, span_s: self.duration(a, still), from_s, ended });
        }
        None
    }

    fn rest(&self, a: usize, b: usize) -> RestPeriod {
        let (first, last) = (self.windows.first_sample(a), self.windows.first_sample(b) - 1);
        RestPeriod { first, last, start: self.samples[first].t, end: self.samples[last].t }
    }

    /// From the first sample of window `a` to the last of window `b - 1`, s.
    fn duration(&self, a: usize, b: usize) -> f64 {
        let (first, last) = (self.windows.first_sample(a), self.windows.first_sample(b) - 1);
        self.samples[last].t.seconds_since(self.samples[first].t)
    }

    /// The mean sample period, s.
    fn period(&self) -> f64 {
        let n = self.samples.len();
        self.samples[n - 1].t.seconds_since(self.samples[0].t) / (n - 1) as f64
    }

    fn no_rest(&self) -> InitError {
        let none = Rejected { windows: 0, span_s: 0.0, from_s: 0.0, ended: StretchEnd::EndOfData };
        let longest = self.longest.unwrap_or(none);
        InitError::NoRestPeriod {
            needed_s: self.min_duration_s,
            longest_s: longest.span_s,
            longest_from_s: longest.from_s,
            ended: longest.ended,
        }
    }
}
