//! Whether the IMU has been still over the last scans: the zero-velocity stage's second
//! witness. The radar alone cannot tell a drone creeping at a few cm/s from one at rest
//! (its test is only as sharp as its Doppler noise); at the start of a take-off or the
//! end of a landing the IMU can, because the acceleration that starts or ends the motion
//! shifts the mean specific force.
//!
//! Each scan's IMU window (the samples since the previous scan) gives the mean specific
//! force and angular rate and, from their scatter, the σ of those means. The IMU is still
//! when the latest `windows` windows all agree with their common mean within
//! `floor + k σ` per axis (the sensors' rest detector uses the same test on its
//! sub-windows; docs/imu.md, "Rest detection").
//!
//! A filter started from a rest ([`ImuStillness::continue_rest`]) has already seen the IMU
//! still: until the first window that departs from that rest's means, every window that
//! agrees with them is still at once, so the end of the start's rest is not lost to the
//! `windows` the test otherwise needs.

use nalgebra::Vector3;
use sensors::ImuSample;
use std::collections::VecDeque;

/// Means of one window and the σ of those means, per axis.
#[derive(Clone, Copy, Debug, PartialEq)]
struct WindowMeans {
    accel: Vector3<f64>,
    gyro: Vector3<f64>,
    accel_sigma: Vector3<f64>,
    gyro_sigma: Vector3<f64>,
    samples: usize,
}

impl WindowMeans {
    fn of(samples: &[ImuSample]) -> Option<Self> {
        let n = samples.len();
        if n < 2 {
            return None;
        }
        let mean = |f: &dyn Fn(&ImuSample) -> Vector3<f64>| samples.iter().map(f).sum::<Vector3<f64>>() / n as f64;
        let (accel, gyro) = (mean(&|s| s.accel), mean(&|s| s.gyro));
        let sigma = |f: &dyn Fn(&ImuSample) -> Vector3<f64>, m: &Vector3<f64>| {
            let var = samples.iter().map(|s| (f(s) - m).map(|x| x * x)).sum::<Vector3<f64>>() / (n - 1) as f64;
            var.map(|v| (v / n as f64).sqrt())
        };
        Some(WindowMeans {
            accel_sigma: sigma(&|s| s.accel, &accel),
            gyro_sigma: sigma(&|s| s.gyro, &gyro),
            accel,
            gyro,
            samples: n,
        })
    }
}

/// The IMU-stillness test over the latest windows.
#[derive(Clone, Debug)]
pub struct ImuStillness {
    windows: usize,
    /// Smallest mean shift that is motion: m/s², rad/s.
    accel_floor: f64,
    gyro_floor: f64,
    /// k of `floor + k σ`.
    sigma_factor: f64,
    recent: VecDeque<WindowMeans>,
    /// The means of the rest the filter started from, while the IMU stays in it.
    start_rest: Option<WindowMeans>,
}

impl ImuStillness {
    pub fn new(windows: usize, accel_floor: f64, gyro_floor: f64, sigma_factor: f64) -> Self {
        ImuStillness {
            windows: windows.max(1),
            accel_floor,
            gyro_floor,
            sigma_factor,
            recent: VecDeque::new(),
            start_rest: None,
        }
    }

    /// Adds the window of one scan at which the radar says rest; true when the latest
    /// `windows` such windows in a row agree.
    pub fn observe(&mut self, samples: &[ImuSample]) -> bool {
        let Some(w) = WindowMeans::of(samples) else {
            self.recent.clear(); // Too few samples to tell; the start's rest stands.
            return false;
        };
        self.recent.push_back(w);
        while self.recent.len() > self.windows {
            self.recent.pop_front();
        }
        if let Some(rest) = self.start_rest {
            if self.matches(&w, &rest) {
                return true;
            }
            self.start_rest = None;
        }
        self.recent.len() == self.windows && self.agree()
    }

    /// The filter starts from a rest whose IMU samples are `rest`: windows that agree
    /// with its means are still without waiting for `windows` of them (None of fewer
    /// than two samples).
    pub fn continue_rest(&mut self, rest: &[ImuSample]) {
        self.start_rest = WindowMeans::of(rest);
    }

    /// The latest window's mean angular rate and the σ of that mean, rad/s, per axis (None
    /// before a window): from the start's rest's scatter while the IMU is in it, else from
    /// the window's own.
    pub fn latest_gyro(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.recent.back().map(|w| match &self.start_rest {
            Some(rest) => (w.gyro, rest.gyro_sigma * (rest.samples as f64 / w.samples as f64).sqrt()),
            None => (w.gyro, w.gyro_sigma),
        })
    }

    /// A scan at which the radar says motion breaks the run. The start's rest survives it
    /// while the scan's IMU window `samples` still agrees with that rest: the radar's test
    /// fails on about one still scan in a hundred by design, and at the first scans, before
    /// the Doppler noise is learnt, on a noisier radar than configured.
    pub fn radar_moving(&mut self, samples: &[ImuSample]) {
        self.recent.clear();
        let departed = match (self.start_rest, WindowMeans::of(samples)) {
            (Some(rest), Some(w)) => !self.matches(&w, &rest),
            _ => false, // No rest to leave, or too few samples to tell.
        };
        if departed {
            self.start_rest = None;
        }
    }

    /// Forgets the windows and the start's rest.
    pub fn reset(&mut self) {
        self.recent.clear();
        self.start_rest = None;
    }

    /// `w` within `floor + k σ` of the start's rest per axis: σ of the difference of the
    /// two means from the rest's scatter (a window of a few samples measures its own badly).
    fn matches(&self, w: &WindowMeans, rest: &WindowMeans) -> bool {
        let scale = (rest.samples as f64 * (1.0 / w.samples as f64 + 1.0 / rest.samples as f64)).sqrt();
        self.within(&w.accel, &rest.accel, &(rest.accel_sigma * scale), self.accel_floor)
            && self.within(&w.gyro, &rest.gyro, &(rest.gyro_sigma * scale), self.gyro_floor)
    }

    fn agree(&self) -> bool {
        let n = self.recent.len() as f64;
        let accel = self.recent.iter().map(|w| w.accel).sum::<Vector3<f64>>() / n;
        let gyro = self.recent.iter().map(|w| w.gyro).sum::<Vector3<f64>>() / n;
        self.recent.iter().all(|w| {
            self.within(&w.accel, &accel, &w.accel_sigma, self.accel_floor)
                && self.within(&w.gyro, &gyro, &w.gyro_sigma, self.gyro_floor)
        })
    }

    /// `|x − m| ≤ floor + k σ` on every axis.
    fn within(&self, x: &Vector3<f64>, m: &Vector3<f64>, sigma: &Vector3<f64>, floor: f64) -> bool {
        (0..3).all(|k| (x[k] - m[k]).abs() <= floor + self.sigma_factor * sigma[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use eskf::Time;

    fn window(start: f64, accel: impl Fn(f64) -> Vector3<f64>) -> Vec<ImuSample> {
        (0..20)
            .map(|k| {
                let t = start + k as f64 * 0.005;
                // A deterministic ±0.02 m/s² scatter, the size of a drone IMU's white noise.
                let wiggle = if k % 2 == 0 { 0.02 } else { -0.02 };
                ImuSample { t: Time::from_secs_f64(t), accel: accel(t).add_scalar(wiggle), gyro: Vector3::zeros() }
            })
            .collect()
    }

    const G: Vector3<f64> = Vector3::new(0.0, 0.0, 9.81);

    /// 2 s of rest before the start (20 windows of its scatter).
    fn rest_before_start() -> Vec<ImuSample> {
        (0..20).flat_map(|k| window(-2.0 + k as f64 * 0.1, |_| G)).collect()
    }

    /// A test of 5 windows that has started from `rest`.
    fn started_from(rest: &[ImuSample]) -> ImuStillness {
        let mut still = ImuStillness::new(5, 0.02, 0.002, 3.0);
        still.continue_rest(rest);
        still
    }

    #[test]
    fn still_after_enough_agreeing_windows_and_not_once_the_acceleration_shifts() {
        let g = Vector3::new(0.0, 0.0, 9.81);
        let mut still = ImuStillness::new(5, 0.02, 0.002, 3.0);
        let verdicts: Vec<bool> = (0..7).map(|k| still.observe(&window(k as f64 * 0.1, |_| g))).collect();
        assert_eq!(verdicts, [false, false, false, false, true, true, true]);
        // A take-off: the specific force rises by 0.3 m/s² per second from t = 0.7 s. The
        // test breaks within a few windows, while the speed is still under 2 cm/s.
        let ramp = |t: f64| g + Vector3::z() * (0.3 * (t - 0.7)).max(0.0);
        let broke = (7..20).find(|&k| !still.observe(&window(k as f64 * 0.1, ramp))).unwrap();
        let t = broke as f64 * 0.1 + 0.1 - 0.7;
        assert!(broke <= 10 && 0.5 * 0.3 * t * t < 0.02, "broke at window {broke}");
        still.reset();
        assert!(!still.observe(&window(3.0, |_| g)));
        let (gyro, sigma) = still.latest_gyro().unwrap();
        assert_eq!((gyro, sigma), (Vector3::zeros(), Vector3::zeros()));
    }

    #[test]
    fn the_start_rest_is_still_at_once_until_the_imu_leaves_it() {
        let g = G;
        let rest = rest_before_start();
        let mut still = started_from(&rest);
        assert!(still.observe(&window(0.0, |_| g)), "the first window after the start is still");
        // The radar's test failing once (its noise not yet learnt) leaves the rest standing.
        still.radar_moving(&window(0.1, |_| g));
        assert!(still.observe(&window(0.2, |_| g)));
        // The gyro σ of a window is the rest's scatter over the window's samples, not what
        // two equal readings say of themselves (0).
        let wiggle = |k: usize| Vector3::repeat(if k.is_multiple_of(2) { 0.01 } else { -0.01 });
        let rest_g: Vec<ImuSample> =
            rest.iter().enumerate().map(|(k, s)| ImuSample { gyro: wiggle(k), ..*s }).collect();
        let mut noisy = started_from(&rest_g);
        assert!(noisy.observe(&window(0.0, |_| g)[..2]));
        let sigma = noisy.latest_gyro().unwrap().1;
        assert!((sigma.x - 0.01 / 2f64.sqrt()).abs() < 1e-4, "{sigma:?}");
        // A window 0.1 m/s² off the rest's mean ends it: from then on `windows` are needed.
        assert!(!still.observe(&window(0.3, |_| g + Vector3::z() * 0.1)));
        let verdicts: Vec<bool> = (4..10).map(|k| still.observe(&window(k as f64 * 0.1, |_| g))).collect();
        assert_eq!(verdicts, [false, false, false, false, true, true]);
    }

    #[test]
    fn a_radar_motion_with_the_imu_off_its_rest_ends_the_start_rest() {
        let (g, rest) = (G, rest_before_start());
        let mut still = started_from(&rest);
        still.radar_moving(&window(0.0, |_| g + Vector3::x() * 0.1));
        assert!(!still.observe(&window(0.1, |_| g)));
        // Too few samples to tell neither starts nor ends anything.
        let mut still = started_from(&rest);
        still.radar_moving(&window(0.0, |_| g)[..1]);
        assert!(!still.observe(&window(0.05, |_| g)[..1]));
        assert!(still.observe(&window(0.1, |_| g)));
    }
}
