//! Closed-loop flight (`rio fly`): a simulated quadrotor flies the mission with the
//! estimator as its only observer. docs/fly.md describes the models, gains and faults.
//!
//! ```text
//!  mission ──setpoint──► controller ──thrust, torques──► quadrotor (1 kHz)
//!                            ▲                              │ true state
//!                     estimate (observer.rs)        IMU 200 Hz, radar 15 Hz (sim)
//!                            └──── faults: drops, bursts, jitter, delays ◄─┘
//! ```

pub mod controller;
pub mod error;
pub mod faults;
pub mod flight;
pub mod metrics;
pub mod mission;
pub mod observer;
pub mod quadrotor;
pub mod report;

pub use controller::{ControlState, Controller, Gains, Setpoint};
pub use error::{FlyConfigError, FlyError};
pub use faults::{FaultConfig, FaultInjector, ScanFate};
pub use flight::{fly, FlightResult, FlightStats, FlyConfig, LogRow, Outcome};
pub use metrics::{mission_metrics, MissionMetrics};
pub use mission::{LandingConfig, Mission, Phase};
pub use observer::{Observer, StateEstimate};
pub use quadrotor::{MotorCommand, Quadrotor, QuadrotorParams};
