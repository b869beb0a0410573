//! The IMU process model: noise densities, nominal state, strapdown integration,
//! error-state transition and process noise, and initialisation.
//!
//! Conventions (docs/imu.md): world z up, g_W = [0, 0, -9.81]; specific force
//! f = R_WI^T (a_W - g_W); f_meas = f + b_a + n_a, w_meas = w + b_g + n_g;
//! right perturbation R = R_hat Exp(dtheta); error order [dp, dtheta, dv, db_a, db_g].
//! Everything here is pure and framework-agnostic; the SO(3) maps are the
//! framework's (`eskf::so3`), the project's single definition of them.

mod gauge;
mod initialization;
mod noise;
mod process_model;
mod rest;
mod state;
mod strapdown;
mod transition;

pub use gauge::define_world_frame;
pub use initialization::{init_from_rest, init_from_state, ImuInit, InitSigmas, RestInitConfig};
pub use noise::ImuNoise;
pub use process_model::{ImuBlocks, ImuInterval, ImuProcessModel};
pub use rest::{InitError, RestDetector, RestPeriod, RestSensor, StretchEnd};
pub use state::{ImuError, ImuState, IDX_BA, IDX_BG, IDX_P, IDX_THETA, IDX_V, IMU_DOF};
pub use strapdown::{integrate, GRAVITY, GRAVITY_MAGNITUDE};
pub use transition::{propagate, ImuMatrix, ImuPropagation};
