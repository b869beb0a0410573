use crate::error::Result;
use crate::state::{AnyBlockId, State};
use nalgebra::DMatrix;

/// The linearised transition of a process model over one step, over its blocks
/// in the order of [`ProcessModel::blocks`]: `δx⁺ = Φ δx + w`, `w ~ N(0, Q)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// Φ, the error-state transition over the model's blocks (k x k).
    pub phi: DMatrix<f64>,
    /// Q, the process noise covariance over the same blocks (k x k).
    pub q: DMatrix<f64>,
}

impl Transition {
    /// Identity transition and zero noise over `dim` error dimensions.
    pub fn identity(dim: usize) -> Self {
        Transition { phi: DMatrix::identity(dim, dim), q: DMatrix::zeros(dim, dim) }
    }
}

/// A process model: moves the nominal values of some blocks forward and says
/// how their errors evolve. Blocks it does not list are constant.
///
/// ```
/// use eskf::{AnyBlockId, BlockId, Filter, ProcessModel, Result, State, Transition};
/// use nalgebra::Vector2;
///
/// /// Constant velocity in 1D: state [position, velocity], input dt.
/// struct ConstantVelocity { x: BlockId<Vector2<f64>>, blocks: Vec<AnyBlockId>, accel_psd: f64 }
///
/// impl ProcessModel for ConstantVelocity {
///     type Input = f64;
///     fn name(&self) -> &str { "constant velocity" }
///     fn blocks(&self) -> &[AnyBlockId] { &self.blocks }
///     fn propagate(&self, state: &mut State, dt: &f64, out: &mut Transition) -> Result<()> {
///         let x = state.get_mut(self.x)?;
///         x[0] += x[1] * dt;
///         out.phi = nalgebra::dmatrix![1.0, *dt; 0.0, 1.0];
///         let q = self.accel_psd;
///         out.q = nalgebra::dmatrix![q * dt.powi(3) / 3.0, q * dt * dt / 2.0; q * dt * dt / 2.0, q * dt];
///         Ok(())
///     }
/// }
///
/// let mut filter = Filter::new();
/// let x = filter.add_block("x", Vector2::new(0.0, 1.0), &[0.1, 0.1]).unwrap();
/// let model = ConstantVelocity { x, blocks: vec![x.any()], accel_psd: 0.01 };
/// filter.propagate(&model, &0.5).unwrap();
/// assert_eq!(filter.state().get(x).unwrap()[0], 0.5);
/// ```
pub trait ProcessModel {
    /// What one step consumes (e.g. a pair of IMU samples, or a time step).
    type Input: ?Sized;

    /// A short name, used in reports and errors.
    fn name(&self) -> &str;

    /// The blocks this model moves, in the order of Φ and Q.
    fn blocks(&self) -> &[AnyBlockId];

    /// Advances the nominal values of [`blocks`](Self::blocks) over one step and
    /// writes Φ and Q (sized for those blocks) into `out`.
    fn propagate(&self, state: &mut State, input: &Self::Input, out: &mut Transition) -> Result<()>;
}
