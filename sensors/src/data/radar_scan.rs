use eskf::Time;
use nalgebra::Vector3;

/// One detection of an FMCW radar.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadarPoint {
    /// Position in the radar frame (x boresight, y left, z up), metres.
    pub position: Vector3<f64>,
    /// Radial velocity relative to the sensor, m/s, positive when the range grows
    /// (point receding). A static point at unit direction u seen by a radar moving
    /// with velocity v_R (radar frame) has doppler = -u . v_R.
    pub doppler: f64,
    /// Return strength where the sensor reports one (driver units, often dB).
    pub intensity: Option<f64>,
}

/// All detections of one radar measurement cycle, sharing one timestamp.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RadarScan {
    pub t: Time,
    pub points: Vec<RadarPoint>,
}
