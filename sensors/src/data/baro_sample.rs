use eskf::Time;

/// One barometer reading: static air pressure (what sensor_msgs/FluidPressure calls
/// `fluid_pressure`, and baro.csv's `pressure`). Height is not given: see [`crate::baro`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaroSample {
    pub t: Time,
    /// Static air pressure, Pa (about 101325 at sea level).
    pub pressure_pa: f64,
}
