//! # eskf: a generic manifold error-state Kalman filter
//!
//! Build a filter from typed state blocks (SO(3), R^n, your own manifolds), a
//! process model and measurement models; the framework keeps the error-state
//! layout and the covariance consistent, gates updates with chi-squared tests,
//! and checks your Jacobians numerically. docs/framework.md is the guide.
//!
//! * [`Manifold`]: a block's space (`⊞`, `⊟`, reset Jacobian), right perturbations.
//! * [`Filter`]: the nominal [`State`] and its [`Covariance`], changed only together.
//! * [`CloneFifo`], [`LandmarkPool`]: stochastic clones and augmented landmarks.
//! * [`ProcessModel`], [`MeasurementModel`], [`Linearization`]: what plug-ins implement.
//! * [`check_jacobians`], [`check_process_jacobian`]: the public Jacobian checker;
//!   `strategies` (feature `proptest`) generates random states for property tests.
//! * [`UnobservableDirections`]: the opt-in observability-constrained update
//!   ([`Filter::set_unobservable_directions`]).

#![deny(missing_docs)]

pub mod chi2;
mod clone_fifo;
pub mod covariance;
mod error;
mod filter;
mod gating;
mod held;
pub mod jacobian_check;
mod landmark_pool;
pub mod manifold;
mod model;
pub mod state;
pub mod time;
pub mod unobservable;

#[cfg(feature = "proptest")]
pub mod strategies;

pub use clone_fifo::{CloneEntry, CloneFifo};
pub use covariance::{Covariance, CovarianceView, UpdateForm};
pub use error::{FilterError, Result};
pub use filter::{Filter, FilterOptions};
pub use gating::{Gating, GroupVerdict, UpdateReport};
pub use jacobian_check::{
    check_jacobians, check_manifold_laws, check_process_jacobian, CheckOptions, CheckReport, JacobianError,
    ManifoldLawError,
};
pub use landmark_pool::LandmarkPool;
pub use manifold::{so3, Manifold};
pub use model::{BlockJacobian, Linearization, MeasurementModel, Noise, ProcessModel, Transition};
pub use state::{AnyBlockId, BlockId, BlockInfo, BlockKind, State};
pub use time::Time;
pub use unobservable::UnobservableDirections;

/// SO(3) as used for orientation blocks: a Hamilton unit quaternion.
pub type So3 = nalgebra::UnitQuaternion<f64>;

/// The framework guide (docs/framework.md, linked into the package as guide.md so the
/// published crate carries it), compiled here so its examples are doc-tests.
#[doc = include_str!("../guide.md")]
pub mod guide {}
