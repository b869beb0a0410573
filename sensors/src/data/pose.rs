use eskf::Time;
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

/// A timestamped pose of the IMU (body) frame in the world frame, as in a TUM file
/// or a ground-truth topic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StampedPose {
    pub t: Time,
    /// World-frame position of the IMU origin, metres.
    pub position: Vector3<f64>,
    /// R_WI as a Hamilton unit quaternion: rotates IMU-frame vectors into the world frame.
    pub orientation: UnitQuaternion<f64>,
}

/// Position and orientation covariance of one estimate (m², rad²; orientation in the body
/// frame, right perturbation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PoseCovariance {
    pub position: Matrix3<f64>,
    pub orientation: Matrix3<f64>,
}

impl PoseCovariance {
    /// Diagonal covariance from standard deviations .
    pub fn from_sigmas(position_sigma: [f64; 3], orientation_sigma: [f64; 3]) -> Self {
        let sq = |s: [f64; 3]| Matrix3::from_diagonal(&Vector3::from(s).map(|x| x * x));
        PoseCovariance { position: sq(position_sigma), orientation: sq(orientation_sigma) }
    }
}

/// The pose of a sensor in the IMU frame (e.g. the radar-to-IMU extrinsics):
/// a sensor-frame point p_S maps to p_I = rotation * p_S + translation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extrinsics {
    /// Sensor origin expressed in the IMU frame, metres.
    pub translation: Vector3<f64>,
    /// R_IS: rotates sensor-frame vectors into the IMU frame.
    pub rotation: UnitQuaternion<f64>,
}

impl Extrinsics {
    pub fn identity() -> Self {
        Extrinsics { translation: Vector3::zeros(), rotation: UnitQuaternion::identity() }
    }

    pub fn isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.translation), self.rotation)
    }

    /// Maps a point from the sensor frame into the IMU frame.
    pub fn sensor_to_imu(&self, p_sensor: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p_sensor + self.translation
    }
}

impl Default for Extrinsics {
    fn default() -> Self {
        Self::identity()
    }
}
