use eskf::Time;
use nalgebra::Vector3;

/// One IMU reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    pub t: Time,
    /// Specific force f = R_WI^T (a_W - g_W), IMU frame, m/s^2. At rest and level: [0, 0, +9.81].
    pub accel: Vector3<f64>,
    /// Angular rate of the IMU frame relative to the world, IMU frame, rad/s.
    pub gyro: Vector3<f64>,
}

impl ImuSample {
    /// Every reading finite (a driver fault otherwise; the estimator skips such a sample).
    pub fn is_finite(&self) -> bool {
        self.accel.iter().chain(self.gyro.iter()).all(|c| c.is_finite())
    }
}
