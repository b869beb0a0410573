//! The radar-inertial simulator: a drone flying a smooth trajectory in a room of
//! static scatterers, seen by a consumer IMU, a TI AWR1843-like FMCW radar and a barometer.
//! docs/simulator.md describes the models, defaults and measured figures.
//!
//! ```no_run
//! use rio_sim::{simulate, SimConfig};
//! let sim = simulate(&SimConfig::default())?;
//! sim.write_dataset("/tmp/mission")?;
//! # Ok::<(), rio_sim::SimError>(())
//! ```

pub mod baro;
pub mod config;
pub mod error;
pub mod flat_trajectory;
pub mod imu;
mod jet;
pub mod noise_scale;
mod polynomial;
pub mod radar;
pub mod rng;
pub mod scenario;
pub mod simulation;
pub mod world;

pub use baro::BaroConfig;
pub use config::SimConfig;
pub use error::{SimConfigError, SimError, TrajectoryError};
pub use flat_trajectory::{FlatTrajectory, SegmentTiming, Waypoint};
pub use imu::{ImuConfig, ImuTruth};
pub use noise_scale::{check_noise_scale, scale_sensor_noise, BadNoiseScale};
pub use radar::{wrap_doppler, Mounting, PointTruth, RadarConfig, RadarModel};
pub use scenario::{MissionConfig, RandomFlightConfig, Scenario};
pub use simulation::{simulate, ScanTruth, SimStats, Simulation};
pub use world::{Scatterer, ScattererKind, World, WorldConfig};
