//! The barometer: from static air pressure to height, for a measurement model.
//!
//! A [`crate::data::BaroSample`] carries pressure only; what a height is depends on the
//! reference pressure, which a filter estimates along with the sensor's slow drift
//! (dataset-format.md, baro.csv).

mod standard_atmosphere;

pub use standard_atmosphere::{height_m, height_per_pa, pressure_pa, ALTITUDE_SCALE_M, EXPONENT, SEA_LEVEL_PA};
