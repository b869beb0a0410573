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
}

impl ImuStillness {
    pub fn new(windows: usize, accel_floor: f64, gyro_floor: f64, sigma_factor: f64) -> Self {
        ImuStillness { windows: windows.max(1), accel_floor, gyro_floor, sigma_factor, recent: VecDeque::new() }
    }

    /// Adds the window of one scan at which the radar says rest; true when the latest
    /// `windows` such windows in a row agree.
    pub fn observe(&mut self, samples: &[ImuSample]) -> bool {
        let Some(w) = WindowMeans::of(samples) else {
            self.reset();
            return false;
        };
        self.recent.push_back(w);
        while self.recent.len() > self.windows {
            self.recent.pop_front();
        }
        self.recent.len() == self.windows && self.agree()
    }

    /// The latest window's mean angular rate and the σ of that mean from the window's own
    /// scatter, rad/s, per axis (None before a window).
    pub fn latest_gyro(&self) -> Option<(Vector3<f64>, Vector3<f64>)> {
        self.recent.back().map(|w| (w.gyro, w.gyro_sigma))
    }

    /// A scan at which the radar says motion breaks the run.
    pub fn reset(&mut self) {
        self.recent.clear();
    }

    fn agree(&self) -> bool {
        let n = self.recent.len() as f64;
        let accel = self.recent.iter().map(|w| w.accel).sum::<Vector3<f64>>() / n;
        let gyro = self.recent.iter().map(|w| w.gyro).sum::<Vector3<f64>>() / n;
        let within = |x: &Vector3<f64>, m: &Vector3<f64>, s: &Vector3<f64>, floor: f64| {
            (0..3).all(|k| (x[k] - m[k]).abs() <= floor + self.sigma_factor * s[k])
        };
        self.recent.iter().all(|w| {
            within(&w.accel, &accel, &w.accel_sigma, self.accel_floor)
                && within(&w.gyro, &gyro, &w.gyro_sigma, self.gyro_floor)
        })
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
}
