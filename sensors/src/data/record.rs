use super::{BaroSample, ImuSample, RadarScan, StampedPose};
use eskf::Time;

/// One item of a recording, as every reader yields them: time-ordered.
#[derive(Clone, Debug, PartialEq)]
pub enum Record {
    Imu(ImuSample),
    Radar(RadarScan),
    /// Ground truth where the recording carries it (a TUM file, a PoseStamped topic).
    GroundTruth(StampedPose),
    /// Static air pressure from a barometer (baro.csv, sensor_msgs/FluidPressure).
    Baro(BaroSample),
}

impl Record {
    pub fn time(&self) -> Time {
        match self {
            Record::Imu(s) => s.t,
            Record::Radar(s) => s.t,
            Record::GroundTruth(p) => p.t,
            Record::Baro(b) => b.t,
        }
    }
}
