use eskf::Time;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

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
