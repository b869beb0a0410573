//! State-block spaces.
//!
//! Every block of the state lives on a manifold with a vector tangent space.
//! One convention for the whole project (docs/conventions.md):
//!
//! * `x ⊞ δ` perturbs on the right (locally): for SO(3), `R ⊞ δθ = R · Exp(δθ)`;
//!   for R^n, `x ⊞ δ = x + δ`.
//! * `y ⊟ x` is its inverse: for SO(3), `Log(Rxᵀ · Ry)`; for R^n, `y − x`.
//!
//! So `(x ⊞ δ) ⊟ x = δ` and `x ⊞ (y ⊟ x) = y`.

mod rn;
pub mod so3;

/// A space a state block lives in: a manifold with `DOF`-dimensional tangent space.
///
/// Implemented for `nalgebra::SVector<f64, N>` (R^N), `f64` (R^1) and
/// `nalgebra::UnitQuaternion<f64>` (SO(3) as a Hamilton unit quaternion). A plug-in may
/// implement it for its own types (e.g. S^2 for a direction); the laws
/// `(x ⊞ δ) ⊟ x = δ` and `x ⊞ (y ⊟ x) = y` must hold near `x`, and
/// [`check_manifold_laws`](crate::jacobian_check::check_manifold_laws) tests them.
pub trait Manifold: Clone + std::fmt::Debug + Send + Sync + 'static {
    /// Dimension of the tangent space (of the error state of this block).
    const DOF: usize;

    /// `self ⊞ delta`, with `delta.len() == DOF`.
    fn boxplus(&self, delta: &[f64]) -> Self;

    /// `self ⊟ other`, written into `out` (`out.len() == DOF`).
    fn boxminus(&self, other: &Self, out: &mut [f64]);

    /// The Jacobian G of the error reset after the correction `delta` was
    /// injected into the nominal value: the covariance of the new error is
    /// `G P Gᵀ`. Written row-major into `out` (DOF x DOF); returns `false` when G
    /// is the identity (vector spaces), so the filter can skip it.
    fn reset_jacobian(_delta: &[f64], _out: &mut [f64]) -> bool {
        false
    }

    /// All parameters finite (no NaN, no infinity) and, where it applies, normalised.
    fn is_valid(&self) -> bool;
}
