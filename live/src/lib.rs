//! `rio live`: the estimator on a drone without ROS (docs/live.md). The TI radar's data port
//! and the autopilot's MAVLink each have a thread ([`radar`], [`autopilot`]) that hands
//! [`event::LiveEvent`]s to the estimator's thread ([`session`]), which starts from the
//! first rest, runs on the autopilot's clock, sends ODOMETRY back through the MAVLink
//! bridge and prints a [`status`] line once a second.

pub mod autopilot;
pub mod event;
pub mod radar;
pub mod session;
pub mod status;

pub use autopilot::{AutopilotError, AutopilotLink, AutopilotLinkError};
pub use event::{HostClock, InputWarning, LiveEvent};
pub use radar::RadarInput;
pub use session::{run_session, SessionConfig, SessionOutcome};
pub use status::{Phase, Status};
