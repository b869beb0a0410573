//! One estimate at IMU rate, as `rio run` records it and `rio live` sends it: the state,
//! its pose covariance and the extrinsics at that time.

use eskf::Time;
use sensors::imu::ImuState;
use sensors::{Extrinsics, PoseCovariance};

/// One estimate at IMU rate.
#[derive(Clone, Copy, Debug)]
pub struct Estimate {
    pub t: Time,
    pub state: ImuState,
    /// Position and orientation covariance blocks (m², rad²; orientation in the body frame).
    pub covariance: PoseCovariance,
    /// Diagonal of the IMU error-state covariance [δp, δθ, δv, δb_a, δb_g].
    pub imu_variance: [f64; 15],
    /// The radar-to-IMU extrinsics estimated at this time.
    pub extrinsics: Extrinsics,
}

impl Estimate {
    /// Position standard deviations per axis, m.
    pub fn position_sigma(&self) -> [f64; 3] {
        std::array::from_fn(|k| self.covariance.position[(k, k)].max(0.0).sqrt())
    }
}
