//! A persistent landmark's world position from one current detection, with what
//! the filter needs to augment its state and covariance with it.

use super::{PointNoise, PoseBlocks, RadarExtrinsics};
use eskf::so3::hat;
use eskf::{AnyBlockId, BlockId, Filter, FilterError, LandmarkPool, Result, State};
use nalgebra::{DMatrix, Matrix3, Vector3};

/// A landmark initialised from a detection `r` (radar frame) at the current pose:
///
/// ```text
/// l = p_WI + R_WI (t_IR + R_IR r)          (eq. 6 solved for l)
/// δl = δp + (−R_WI [t_IR + R_IR r]×) δθ + R_WI δt + (−R_WI R_IR [r]×) δθ_IR + G n,
/// G = R_WI R_IR,   n ~ N(0, Σ_r)
/// ```
///
/// so that the filter's augmentation gives `P_ll = J P Jᵀ + G Σ_r Gᵀ` and
/// `P_lx = J P_x·`. Pass it to [`LandmarkInit::insert`], or pass `jacobians` and
/// [`measurement`](LandmarkInit::measurement) to `LandmarkPool::insert` / `Filter::augment`.
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkInit {
    /// `l`, world frame, m.
    pub position: Vector3<f64>,
    /// `(block, ∂l/∂δ_block)` (3x3 each) for position, orientation, `t_IR`, `R_IR`.
    /// The framework ignores the entries of blocks that are fixed parameters.
    pub jacobians: [(AnyBlockId, DMatrix<f64>); 4],
    /// `G = R_WI R_IR`: how the detection's error moves the landmark.
    pub noise_jacobian: DMatrix<f64>,
    /// `Σ_r`: the detection's covariance, radar frame.
    pub point_covariance: DMatrix<f64>,
}

impl LandmarkInit {
    /// `Some((&G, &Σ_r))`, the `measurement` argument of `LandmarkPool::insert`.
    pub fn measurement(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        Some((&self.noise_jacobian, &self.point_covariance))
    }

    /// Adds the landmark to `pool` (augmenting `filter`), with `payload`.
    pub fn insert<T>(
        &self,
        pool: &mut LandmarkPool<T>,
        filter: &mut Filter,
        payload: T,
    ) -> Result<BlockId<Vector3<f64>>> {
        pool.insert(filter, self.position, &self.jacobians, self.measurement(), payload)
    }
}

/// Initialises a landmark from `point` (radar frame) seen at `pose`, with the
/// detection's covariance from `noise`. Fails for a non-finite point, or a point
/// closer than [`MIN_RANGE`](super::MIN_RANGE) with spherical noise.
pub fn initialize_landmark(
    state: &State,
    pose: &PoseBlocks,
    extrinsics: &RadarExtrinsics,
    point: &Vector3<f64>,
    noise: &PointNoise,
) -> Result<LandmarkInit> {
    if !point.iter().all(|x| x.is_finite()) {
        return Err(FilterError::model("landmark init", format!("detection {point:?} is not finite")));
    }
    let (p_wi, r_wi) = pose.read(state)?;
    let (t_ir, r_ir) = extrinsics.read_matrices(state)?;
    let in_imu = t_ir + r_ir * point;
    let g = r_wi * r_ir;
    let dense = |m: Matrix3<f64>| DMatrix::from_column_slice(3, 3, m.as_slice());
    Ok(LandmarkInit {
        position: p_wi + r_wi * in_imu,
        jacobians: [
            (pose.position.any(), DMatrix::identity(3, 3)),
            (pose.orientation.any(), dense(-r_wi * hat(&in_imu))),
            (extrinsics.translation.any(), dense(r_wi)),
            (extrinsics.rotation.any(), dense(-g * hat(point))),
        ],
        noise_jacobian: dense(g),
        point_covariance: dense(noise.covariance(point)?),
    })
}
