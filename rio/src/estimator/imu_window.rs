//! The IMU's readings around a scan's measurement time, averaged over a window centred
//! on it: the acceleration and angular rate through which the radar time offset moves
//! the scan's predictions (docs/rio-models.md, "Radar time offset").
//!
//! Why averaged, and why centred. The offset's Jacobian in the Doppler update is the
//! radar's acceleration. One accelerometer sample measures it with the sensor's whole
//! white noise (0.3 m/s² per sample for 0.03 m/s²/√Hz at 200 Hz, against 0.1–0.2 m/s² of
//! real acceleration on a gentle flight), and that noise is also in the velocity the filter
//! integrated: errors in the variables, which scatter the offset far beyond its σ. An
//! average over samples before the scan only is correlated with the integrated velocity
//! one way (the estimate is biased by −80 ms and more); samples after the scan are
//! correlated with the next scans' predictions the other way, and a window centred on the
//! measurement time cancels the two.

use nalgebra::Vector3;
use sensors::ImuSample;
use std::collections::VecDeque;

/// The IMU samples seen recently, to average around a measurement time.
#[derive(Clone, Debug)]
pub(super) struct ImuWindow {
    /// Half the window's width, s (0: no averaging).
    half_width_s: f64,
    /// The samples pushed so far, oldest first, back to twice the half width.
    seen: VecDeque<ImuSample>,
}

impl ImuWindow {
    /// A window `width_s` wide (0 or less: none).
    pub(super) fn new(width_s: f64) -> Self {
        ImuWindow { half_width_s: (0.5 * width_s).max(0.0), seen: VecDeque::new() }
    }

    /// True when the window averages anything.
    pub(super) fn is_active(&self) -> bool {
        self.half_width_s > 0.0
    }

    /// Keeps `sample` (pushed to the estimator, in time order) and forgets those too old
    /// to fall in a window around any measurement still to come.
    pub(super) fn record(&mut self, sample: ImuSample) {
        if !self.is_active() {
            return;
        }
        let keep_from = sample.t.plus_seconds(-2.0 * self.half_width_s);
        while self.seen.front().is_some_and(|s| s.t < keep_from) {
            self.seen.pop_front();
        }
        self.seen.push_back(sample);
    }

    /// The mean reading over the samples within `h` of `at.t`: the samples seen and
    /// `ahead`, those not yet pushed (in time order; only the ones within are read). `h` is
    /// the half width, shortened to what the samples reach on either side so that the
    /// window stays centred. `at` itself (the reading at the measurement time) where no
    /// sample lies within.
    pub(super) fn centred_mean(&self, at: &ImuSample, ahead: &[ImuSample]) -> ImuSample {
        let Some(first) = self.seen.front() else { return *at };
        let last = ahead.last().or(self.seen.back()).expect("seen is not empty");
        let h = self.half_width_s.min(at.t.seconds_since(first.t)).min(last.t.seconds_since(at.t));
        if h <= 0.0 {
            return *at;
        }
        let (lo, hi) = (at.t.plus_seconds(-h), at.t.plus_seconds(h));
        let seen = self.seen.iter().filter(|s| s.t >= lo && s.t <= hi);
        // A non-finite reading ahead (a driver fault the estimator will skip) is left out.
        let ahead = ahead.iter().take_while(|s| s.t <= hi).filter(|s| s.t >= lo && is_finite(s));
        let within = seen.chain(ahead);
        let (mut accel, mut gyro, mut n) = (Vector3::zeros(), Vector3::zeros(), 0usize);
        for s in within {
            accel += s.accel;
            gyro += s.gyro;
            n += 1;
        }
        match n {
            0 => *at,
            n => ImuSample { t: at.t, accel: accel / n as f64, gyro: gyro / n as f64 },
        }
    }
}

fn is_finite(s: &ImuSample) -> bool {
    s.accel.iter().chain(s.gyro.iter()).all(|c| c.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use eskf::Time;

    /// Samples at 100 Hz whose x acceleration is their time in seconds.
    fn ramp(from_s: f64, to_s: f64) -> Vec<ImuSample> {
        let n = ((to_s - from_s) * 100.0).round() as usize;
        (0..=n)
            .map(|k| {
                let t = from_s + k as f64 * 0.01;
                ImuSample {
                    t: Time::from_secs_f64(t),
                    accel: Vector3::new(t, 0.0, 9.81),
                    gyro: Vector3::new(0.0, 0.0, -t),
                }
            })
            .collect()
    }

    fn at(t: f64) -> ImuSample {
        ImuSample { t: Time::from_secs_f64(t), accel: Vector3::new(-1.0, -1.0, -1.0), gyro: Vector3::zeros() }
    }

    #[test]
    fn a_centred_mean_of_a_ramp_is_its_value_at_the_centre() {
        let samples = ramp(0.0, 2.0);
        let mut window = ImuWindow::new(0.5);
        let split = samples.iter().position(|s| s.t > Time::from_secs_f64(1.0)).unwrap();
        samples[..split].iter().for_each(|s| window.record(*s));
        let mean = window.centred_mean(&at(1.0), &samples[split..]);
        assert!((mean.accel.x - 1.0).abs() < 1e-9, "{}", mean.accel.x);
        assert!((mean.gyro.z + 1.0).abs() < 1e-9);
        assert_eq!(mean.accel.z, 9.81);
        assert_eq!(mean.t, Time::from_secs_f64(1.0));
    }

    #[test]
    fn the_window_shrinks_to_stay_centred_where_samples_run_out() {
        // Only 0.05 s of samples after the measurement: the window is ±0.05 s, not
        // 0.25 s back and 0.05 s ahead (which would lag the ramp).
        let samples = ramp(0.0, 1.05);
        let mut window = ImuWindow::new(0.5);
        samples.iter().for_each(|s| window.record(*s));
        let mean = window.centred_mean(&at(1.0), &[]);
        assert!((mean.accel.x - 1.0).abs() < 1e-9, "{}", mean.accel.x);
        // At the start of the recording it is as short on the past side.
        let mut start = ImuWindow::new(0.5);
        ramp(0.0, 0.3).iter().for_each(|s| start.record(*s));
        let mean = start.centred_mean(&at(0.03), &[]);
        assert!((mean.accel.x - 0.03).abs() < 1e-9, "{}", mean.accel.x);
    }

    #[test]
    fn with_no_sample_ahead_or_no_width_it_is_the_reading_at_the_measurement() {
        let samples = ramp(0.0, 1.0);
        let mut window = ImuWindow::new(0.5);
        samples.iter().for_each(|s| window.record(*s));
        assert_eq!(window.centred_mean(&at(1.0), &[]).accel, at(1.0).accel);
        let mut none = ImuWindow::new(0.0);
        samples.iter().for_each(|s| none.record(*s));
        assert!(!none.is_active());
        assert_eq!(none.centred_mean(&at(0.5), &[]).accel, at(0.5).accel);
    }

    #[test]
    fn a_non_finite_reading_ahead_is_left_out() {
        let mut samples = ramp(0.0, 2.0);
        let split = samples.iter().position(|s| s.t > Time::from_secs_f64(1.0)).unwrap();
        samples[split + 3].accel.x = f64::NAN;
        samples[split + 4].gyro.y = f64::INFINITY;
        let mut window = ImuWindow::new(0.5);
        samples[..split].iter().for_each(|s| window.record(*s));
        let mean = window.centred_mean(&at(1.0), &samples[split..]);
        assert!(mean.accel.iter().chain(mean.gyro.iter()).all(|c| c.is_finite()));
        assert!((mean.accel.x - 1.0).abs() < 0.01, "{}", mean.accel.x);
    }

    #[test]
    fn it_keeps_only_the_samples_a_window_can_still_reach() {
        let mut window = ImuWindow::new(0.2);
        ramp(0.0, 10.0).iter().for_each(|s| window.record(*s));
        assert!(window.seen.len() <= 22, "{}", window.seen.len());
    }
}
