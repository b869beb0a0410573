//! The IMU's readings around a scan's measurement time, averaged over windows centred on
//! it: the angular rate and the acceleration that the scan's models read where they need
//! the IMU rather than the propagation (docs/rio-models.md, "The IMU at a scan").
//!
//! Why averaged, and why centred. The lever arm's velocity `ω × t_IR` and the time
//! offset's Jacobian (the radar's acceleration) are products of an IMU reading and a state.
//! One sample carries the sensor's whole white noise (a consumer gyro 0.03 rad/s, its
//! accelerometer 0.3 m/s² per sample at 200 Hz, against 0.1–0.2 of real rate or
//! acceleration on a gentle flight), and that noise is also in what the filter predicts:
//! errors in the variables, which pull the translation towards the IMU and scatter the
//! offset far beyond its σ. A mean over samples before the scan only is correlated with
//! the integrated velocity one way; samples after the scan are correlated with the next
//! scans' predictions the other way, and a window centred on the measurement time cancels
//! the two.

use nalgebra::Vector3;
use sensors::ImuSample;
use std::collections::VecDeque;

/// The IMU samples seen recently, to average around a measurement time.
#[derive(Clone, Debug)]
pub(super) struct ImuWindow {
    /// Half the width of the angular rate's window, s (0: the sample).
    rate_half_s: f64,
    /// Half the width of the acceleration's window, s (0: the sample).
    acceleration_half_s: f64,
    /// The samples pushed so far, oldest first, back to twice the wider half width.
    seen: VecDeque<ImuSample>,
}

impl ImuWindow {
    /// Windows `rate_half_s` and `acceleration_half_s` to either side of a measurement.
    pub(super) fn new(rate_half_s: f64, acceleration_half_s: f64) -> Self {
        ImuWindow {
            rate_half_s: rate_half_s.max(0.0),
            acceleration_half_s: acceleration_half_s.max(0.0),
            seen: VecDeque::new(),
        }
    }

    /// The wider half width, s.
    fn reach_s(&self) -> f64 {
        self.rate_half_s.max(self.acceleration_half_s)
    }

    /// True when either window averages anything.
    pub(super) fn is_active(&self) -> bool {
        self.reach_s() > 0.0
    }

    /// Keeps `sample` (pushed to the estimator, in time order) and forgets those too old
    /// to fall in a window around any measurement still to come.
    pub(super) fn record(&mut self, sample: ImuSample) {
        if !self.is_active() {
            return;
        }
        let keep_from = sample.t.plus_seconds(-2.0 * self.reach_s());
        while self.seen.front().is_some_and(|s| s.t < keep_from) {
            self.seen.pop_front();
        }
        self.seen.push_back(sample);
    }

    /// The reading at `at.t`: its rate the mean over the rate's window, its acceleration
    /// the mean over the acceleration's, of the samples seen and `ahead` (those not yet
    /// pushed, in time order; only the ones within are read). `at` itself (the reading at
    /// the measurement time) where a window is 0 or holds no sample.
    pub(super) fn centred_mean(&self, at: &ImuSample, ahead: &[ImuSample]) -> ImuSample {
        let gyro = self.mean_within(at, ahead, self.rate_half_s).map_or(at.gyro, |m| m.gyro);
        let accel = self.mean_within(at, ahead, self.acceleration_half_s).map_or(at.accel, |m| m.accel);
        ImuSample { t: at.t, accel, gyro }
    }

    /// The mean over the samples within `h` of `at.t`, `h` the half width `half_s`
    /// shortened to what the samples reach on either side so that the window stays
    /// centred. None where that leaves nothing.
    fn mean_within(&self, at: &ImuSample, ahead: &[ImuSample], half_s: f64) -> Option<ImuSample> {
        let first = self.seen.front()?;
        let last = ahead.last().or(self.seen.back())?;
        let h = half_s.min(at.t.seconds_since(first.t)).min(last.t.seconds_since(at.t));
        if h <= 0.0 {
            return None;
        }
        let (lo, hi) = (at.t.plus_seconds(-h), at.t.plus_seconds(h));
        let seen = self.seen.iter().filter(|s| s.t >= lo && s.t <= hi);
        // A non-finite reading ahead (a driver fault the estimator will skip) is left out.
        let ahead = ahead.iter().take_while(|s| s.t <= hi).filter(|s| s.t >= lo && s.is_finite());
        let (mut accel, mut gyro, mut n) = (Vector3::zeros(), Vector3::zeros(), 0usize);
        for s in seen.chain(ahead) {
            accel += s.accel;
            gyro += s.gyro;
            n += 1;
        }
        (n > 0).then(|| ImuSample { t: at.t, accel: accel / n as f64, gyro: gyro / n as f64 })
    }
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
        let mut window = ImuWindow::new(0.25, 0.25);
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
        let mut window = ImuWindow::new(0.25, 0.25);
        samples.iter().for_each(|s| window.record(*s));
        let mean = window.centred_mean(&at(1.0), &[]);
        assert!((mean.accel.x - 1.0).abs() < 1e-9, "{}", mean.accel.x);
        // At the start of the recording it is as short on the past side.
        let mut start = ImuWindow::new(0.25, 0.25);
        ramp(0.0, 0.3).iter().for_each(|s| start.record(*s));
        let mean = start.centred_mean(&at(0.03), &[]);
        assert!((mean.accel.x - 0.03).abs() < 1e-9, "{}", mean.accel.x);
    }

    #[test]
    fn with_no_sample_ahead_or_no_width_it_is_the_reading_at_the_measurement() {
        let samples = ramp(0.0, 1.0);
        let mut window = ImuWindow::new(0.25, 0.25);
        samples.iter().for_each(|s| window.record(*s));
        assert_eq!(window.centred_mean(&at(1.0), &[]).accel, at(1.0).accel);
        let mut none = ImuWindow::new(0.0, 0.0);
        samples.iter().for_each(|s| none.record(*s));
        assert!(!none.is_active());
        assert_eq!(none.centred_mean(&at(0.5), &[]).accel, at(0.5).accel);
    }

    #[test]
    fn the_rate_and_the_acceleration_have_their_own_windows() {
        // The ramp's rate is -t and its acceleration t: a mean centred at 1.0 is the same
        // however wide, so make the windows tell apart by cutting the ramp's start.
        let samples = ramp(0.9, 1.5);
        let split = samples.iter().position(|s| s.t > Time::from_secs_f64(1.0)).unwrap();
        let mut window = ImuWindow::new(0.05, 0.25);
        samples[..split].iter().for_each(|s| window.record(*s));
        let ahead = &samples[split..];
        // Past reach 0.1 s: the acceleration's window is cut to ±0.1 s, the rate's ±0.05 s,
        // and both stay centred.
        let mean = window.centred_mean(&at(1.0), ahead);
        assert!((mean.gyro.z + 1.0).abs() < 1e-9 && (mean.accel.x - 1.0).abs() < 1e-9);
        // Only the acceleration's window is 0: the rate is averaged, the acceleration is the reading.
        let only_rate = ImuWindow { acceleration_half_s: 0.0, ..window.clone() };
        let mean = only_rate.centred_mean(&at(1.2), ahead);
        assert!((mean.gyro.z + 1.2).abs() < 1e-9, "{}", mean.gyro.z);
        assert_eq!(mean.accel, at(1.2).accel);
    }

    #[test]
    fn a_non_finite_reading_ahead_is_left_out() {
        let mut samples = ramp(0.0, 2.0);
        let split = samples.iter().position(|s| s.t > Time::from_secs_f64(1.0)).unwrap();
        samples[split + 3].accel.x = f64::NAN;
        samples[split + 4].gyro.y = f64::INFINITY;
        let mut window = ImuWindow::new(0.25, 0.25);
        samples[..split].iter().for_each(|s| window.record(*s));
        let mean = window.centred_mean(&at(1.0), &samples[split..]);
        assert!(mean.is_finite());
        assert!((mean.accel.x - 1.0).abs() < 0.01, "{}", mean.accel.x);
    }

    #[test]
    fn it_keeps_only_the_samples_a_window_can_still_reach() {
        let mut window = ImuWindow::new(0.1, 0.1);
        ramp(0.0, 10.0).iter().for_each(|s| window.record(*s));
        assert!(window.seen.len() <= 22, "{}", window.seen.len());
    }
}
