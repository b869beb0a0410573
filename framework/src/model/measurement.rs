use super::Linearization;
use crate::error::Result;
use crate::gating::Gating;
use crate::state::State;

/// A measurement model: a measurement and the function predicting it from the state.
///
/// A model is usually a small struct holding one measurement and the handles
/// of the blocks it reads. `linearize` must be a pure function of the state:
/// the Jacobian checker calls it at perturbed copies.
///
/// ```
/// use eskf::{Filter, Linearization, MeasurementModel, State, BlockId, Result};
/// use nalgebra::{Matrix3, Vector3};
///
/// /// A direct measurement of a 3D position: z = p + n, n ~ N(0, σ² I).
/// struct PositionFix { p: BlockId<Vector3<f64>>, z: Vector3<f64>, sigma: f64 }
///
/// impl MeasurementModel for PositionFix {
///     fn name(&self) -> &str { "position fix" }
///     fn linearize(&self, state: &State) -> Result<Linearization> {
///         let mut lin = Linearization::new(3);
///         lin.residual.copy_from(&(self.z - state.get(self.p)?));
///         lin.set_jacobian(self.p, 0, &Matrix3::identity());
///         for i in 0..3 { lin.set_variance(i, self.sigma * self.sigma); }
///         Ok(lin)
///     }
/// }
///
/// let mut filter = Filter::new();
/// let p = filter.add_block("position", Vector3::zeros(), &[1.0, 1.0, 1.0]).unwrap();
/// let fix = PositionFix { p, z: Vector3::new(0.5, 0.0, 0.0), sigma: 1.0 };
/// eskf::check_jacobians(&fix, filter.state(), &Default::default()).unwrap();
/// let report = filter.update(&fix).unwrap();
/// assert!(report.applied);
/// assert!((filter.state().get(p).unwrap().x - 0.25).abs() < 1e-12);
/// ```
pub trait MeasurementModel {
    /// A short name, used in reports and errors.
    fn name(&self) -> &str;

    /// Residual, per-block Jacobians, noise and gating groups at `state`.
    fn linearize(&self, state: &State) -> Result<Linearization>;

    /// How [`Filter::update`](crate::Filter::update) gates this model.
    fn gating(&self) -> Gating {
        Gating::default()
    }
}
