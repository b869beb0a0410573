//! The motion test: has the mean of either sensor moved between two parts of a
//! stretch of sub-windows, beyond what their within-window scatter allows?

use super::windows::{Moments, RestSensor, Span, Windows};

/// A change of a sensor's mean at a split of a stretch: where, by how much, and
/// what was allowed there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shift {
    pub sensor: RestSensor,
    /// The first window after the split.
    pub at: usize,
    /// |mean after - mean before|, m/s^2 or rad/s.
    pub moved_by: f64,
    /// The largest |mean after - mean before| the test accepts at this split.
    pub allowed: f64,
    /// Samples after the split.
    pub after_samples: f64,
}

impl Shift {
    fn ratio(&self) -> f64 {
        self.moved_by / self.allowed
    }

    /// Whether this is motion (NaN, from 0 / 0, is not).
    pub fn is_motion(&self) -> bool {
        self.ratio() > 1.0
    }
}

/// The split test's settings for one sensor, in per-sample units at the stream's rate.
#[derive(Clone, Copy, Debug)]
pub struct SensorLimits {
    /// Floor on the per-axis variance of one sample: the configured white noise.
    pub variance_floor: f64,
    /// Smallest shift of the mean that counts as motion, whatever the scatter.
    pub shift_floor: f64,
}

/// Two-sample test of the means before and after a split.
#[derive(Clone, Copy, Debug)]
pub struct ShiftTest {
    /// Threshold of the chi-squared (3 dof) statistic of the difference of the means.
    pub chi2: f64,
    pub accel: SensorLimits,
    pub gyro: SensorLimits,
}

impl ShiftTest {
    /// The motion in windows `s..e`, if any: the split where it is clearest, or the
    /// clearest before that (the first motion bounds the rest).
    pub fn earliest(&self, windows: &Windows, s: usize, e: usize) -> Option<Shift> {
        let mut found = self.clearest(windows, s, e).filter(Shift::is_motion)?;
        while let Some(earlier) = self.clearest(windows, s, found.at).filter(Shift::is_motion) {
            found = earlier;
        }
        Some(found)
    }

    /// The split of `s..e` whose shift exceeds its allowance the most.
    fn clearest(&self, windows: &Windows, s: usize, e: usize) -> Option<Shift> {
        let total = windows.span(s, e);
        (s + 1..e)
            .map(|c| {
                let (accel, gyro) = self.both(windows, s, c, &total);
                if gyro.ratio() > accel.ratio() {
                    gyro
                } else {
                    accel
                }
            })
            .fold(None, |best: Option<Shift>, x| match best {
                Some(b) if b.ratio() >= x.ratio() || x.ratio().is_nan() => Some(b),
                _ => Some(x),
            })
    }

    /// Both sensors' shifts at split `c` of the windows from `s` summarised by `total`.
    fn both(&self, windows: &Windows, s: usize, c: usize, total: &Span) -> (Shift, Shift) {
        let before = windows.span(s, c);
        let after = *total - before;
        let split = |sensor, sides: [&Moments; 3]| Shift { at: c, ..self.shift(sensor, sides) };
        (
            split(RestSensor::Accelerometer, [&before.accel, &after.accel, &total.accel]),
            split(RestSensor::Gyroscope, [&before.gyro, &after.gyro, &total.gyro]),
        )
    }

    /// The shift of one sensor's mean between `before` and `after` (parts of `total`):
    /// d = mean_after - mean_before, with per-axis variance var_b/n_b + var_a/n_a.
    /// Each side's per-sample variance is the larger of its own and the whole
    /// stretch's: a few windows alone estimate it poorly, which would give the
    /// statistic heavy tails, and a side that vibrates more must not look like motion.
    /// d^T diag(var)^-1 d is chi-squared with 3 dof for white noise; along d's
    /// direction u it exceeds `chi2` when |d| > sqrt(chi2 / sum u_k^2/var_k): the
    /// allowance (at least the floor).
    fn shift(&self, sensor: RestSensor, [before, after, total]: [&Moments; 3]) -> Shift {
        let lim = match sensor {
            RestSensor::Accelerometer => &self.accel,
            RestSensor::Gyroscope => &self.gyro,
        };
        let pooled = total.sample_variance(lim.variance_floor);
        let var =
            before.sample_variance(0.0).sup(&pooled) / before.n + after.sample_variance(0.0).sup(&pooled) / after.n;
        let d = after.mean() - before.mean();
        let moved_by = d.norm();
        let information: f64 = (0..3).filter(|&k| d[k] != 0.0).map(|k| (d[k] / moved_by).powi(2) / var[k]).sum();
        let statistical = if information > 0.0 { (self.chi2 / information).sqrt() } else { 0.0 };
        let allowed = statistical.max(lim.shift_floor);
        Shift { sensor, at: 0, moved_by, allowed, after_samples: after.n }
    }
}
