//! A point predicted into the current radar frame, with its Jacobians: the geometry
//! every radar stage shares (paper eqs. 5 and 6; docs/rio-models.md, "Radar geometry").
//!
//! A world point `l` (a landmark) and a point `r_p` seen in the radar frame of a past
//! clone `(p_c, R_c)` both map into the current radar frame through the current pose
//! `(p_WI, R_WI)` and the extrinsics `(t_IR, R_IR)`:
//!
//! ```text
//! world:  p_R = R_IRᵀ ( R_WIᵀ (l − p_WI) − t_IR )
//! past:   l = p_c + R_c (t_IR + R_IR r_p),  then as above
//! ```
//!
//! With `a = R_WIᵀ (l − p_WI)` (the point in the current IMU frame), `m = t_IR + R_IR r_p`
//! and right perturbations of every rotation:
//!
//! ```text
//! ∂p_R/∂δp_WI = −R_IRᵀ R_WIᵀ        ∂p_R/∂δθ_WI = R_IRᵀ [a]×       ∂p_R/∂δl = R_IRᵀ R_WIᵀ
//! ∂p_R/∂δt_IR = −R_IRᵀ (+ R_IRᵀ R_WIᵀ R_c for a past point)
//! ∂p_R/∂δR_IR = [p_R]×  (− C [r_p]× for a past point, C = R_IRᵀ R_WIᵀ R_c R_IR = ∂p_R/∂r_p)
//! ∂p_R/∂δp_c = R_IRᵀ R_WIᵀ          ∂p_R/∂δθ_c = −R_IRᵀ R_WIᵀ R_c [m]×
//! ```
//!
//! [`PointInRadarFrame`] wraps it as a measurement model (a radar that reports a known
//! point's position), which is how the property tests check these Jacobians.

use super::{PoseBlocks, RadarExtrinsics, DEFAULT_GATE_PROBABILITY};
use eskf::so3::hat;
use eskf::{AnyBlockId, BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix3, Vector3};

/// The current pose and the extrinsics: what maps a point into the current radar frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RadarGeometry {
    pub pose: PoseBlocks,
    pub extrinsics: RadarExtrinsics,
}

/// A point in the current radar frame and `∂p_R/∂δ` per block.
#[derive(Clone, Debug, PartialEq)]
pub struct RadarFramePoint {
    /// `p_R`, m.
    pub point: Vector3<f64>,
    /// The point in the current IMU frame, `R_IR p_R + t_IR`, m.
    pub in_imu: Vector3<f64>,
    /// `(block, ∂p_R/∂δblock)`; a block listed twice (a clone that is the current pose)
    /// has its terms summed by [`RadarFramePoint::jacobian`].
    pub jacobians: Vec<(AnyBlockId, Matrix3<f64>)>,
    /// `∂p_R/∂r_p` for a past point (the rotation past radar frame → current radar
    /// frame through the extrinsics); `None` for a world point.
    pub past_point_jacobian: Option<Matrix3<f64>>,
}

impl RadarFramePoint {
    /// The summed Jacobian of one block (zero if the point does not depend on it).
    pub fn jacobian(&self, block: AnyBlockId) -> Matrix3<f64> {
        self.jacobians.iter().filter(|(b, _)| *b == block).map(|(_, j)| j).sum()
    }

    /// The distinct blocks the point depends on, in first-listed order.
    pub fn blocks(&self) -> Vec<AnyBlockId> {
        let mut out: Vec<AnyBlockId> = Vec::new();
        for (b, _) in &self.jacobians {
            if !out.contains(b) {
                out.push(*b);
            }
        }
        out
    }
}

impl RadarGeometry {
    /// A landmark (world point block `landmark`) in the current radar frame (eq. 6).
    pub fn landmark(&self, state: &State, landmark: BlockId<Vector3<f64>>) -> Result<RadarFramePoint> {
        let l = *state.get(landmark)?;
        let mut out = self.world_point(state, &l)?;
        let d_landmark = -out.jacobian(self.pose.position.any()); // R_IRᵀ R_WIᵀ
        out.jacobians.push((landmark.any(), d_landmark));
        Ok(out)
    }

    /// A fixed world point `l` in the current radar frame (no landmark block).
    pub fn world_point(&self, state: &State, l: &Vector3<f64>) -> Result<RadarFramePoint> {
        let (p_wi, r_wi) = self.pose.read(state)?;
        let (t_ir, r_ir) = self.extrinsics.read_matrices(state)?;
        let (r_ri, r_iw) = (r_ir.transpose(), r_wi.transpose());
        let a = r_iw * (l - p_wi);
        let point = r_ri * (a - t_ir);
        check_finite(&point)?;
        let jacobians = vec![
            (self.pose.position.any(), -r_ri * r_iw),
            (self.pose.orientation.any(), r_ri * hat(&a)),
            (self.extrinsics.translation.any(), -r_ri),
            (self.extrinsics.rotation.any(), hat(&point)),
        ];
        Ok(RadarFramePoint { point, in_imu: a, jacobians, past_point_jacobian: None })
    }

    /// A point `past` seen in the radar frame of `clone` in the current radar frame (eq. 5).
    pub fn past_point(&self, state: &State, clone: &PoseBlocks, past: &Vector3<f64>) -> Result<RadarFramePoint> {
        let (p_c, r_c) = clone.read(state)?;
        let (t_ir, r_ir) = self.extrinsics.read_matrices(state)?;
        let m = t_ir + r_ir * past;
        let mut out = self.world_point(state, &(p_c + r_c * m))?;
        let r_iw = self.pose.read(state)?.1.transpose();
        let to_current = r_ir.transpose() * r_iw * r_c; // R_IRᵀ R_WIᵀ R_c
        let c = to_current * r_ir;
        out.jacobians.extend([
            (clone.position.any(), to_current * r_c.transpose()),
            (clone.orientation.any(), -to_current * hat(&m)),
            (self.extrinsics.translation.any(), to_current),
            (self.extrinsics.rotation.any(), -c * hat(past)),
        ]);
        out.past_point_jacobian = Some(c);
        Ok(out)
    }

    /// The covariance of a predicted point, `J P Jᵀ` over the blocks it depends on that
    /// the filter estimates (cross terms included).
    pub fn covariance(&self, filter: &mut eskf::Filter, predicted: &RadarFramePoint) -> Result<Matrix3<f64>> {
        let blocks: Vec<AnyBlockId> =
            predicted.blocks().into_iter().filter(|b| matches!(filter.state().range(*b), Ok(Some(_)))).collect();
        let p_sub = filter.covariance_of(&blocks)?;
        let jac: Vec<Matrix3<f64>> = blocks.iter().map(|b| predicted.jacobian(*b)).collect();
        let mut cov = Matrix3::zeros();
        for (a, ja) in jac.iter().enumerate() {
            for (b, jb) in jac.iter().enumerate() {
                let block = Matrix3::from_fn(|i, j| p_sub[(3 * a + i, 3 * b + j)]);
                cov += ja * block * jb.transpose();
            }
        }
        Ok(0.5 * (cov + cov.transpose()))
    }
}

fn check_finite(point: &Vector3<f64>) -> Result<()> {
    if point.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(FilterError::model("radar geometry", format!("predicted point {point:?} is not finite")))
    }
}

/// Where a [`PointInRadarFrame`] observation's point lives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ObservedPoint {
    /// A landmark block of the state.
    Landmark(BlockId<Vector3<f64>>),
    /// A point seen in the radar frame of a past clone.
    Past { clone: PoseBlocks, point: Vector3<f64> },
}

/// The measured radar-frame position of a known point: `z = p_R + n`, `n ~ N(0, σ² I)`,
/// three rows, gated as one group. The residual's Jacobians are those of
/// [`RadarGeometry`] (the past point's own noise is not modelled here).
#[derive(Clone, Debug, PartialEq)]
pub struct PointInRadarFrame {
    pub geometry: RadarGeometry,
    pub observed: ObservedPoint,
    /// The measured position in the current radar frame, m.
    pub measured: Vector3<f64>,
    pub sigma: f64,
    probability: f64,
}

crate::models::gated_model!(PointInRadarFrame);

impl PointInRadarFrame {
    pub fn new(geometry: RadarGeometry, observed: ObservedPoint, measured: Vector3<f64>, sigma: f64) -> Result<Self> {
        super::check_sigma("radar point", "sigma", sigma)?;
        Ok(PointInRadarFrame { geometry, observed, measured, sigma, probability: DEFAULT_GATE_PROBABILITY })
    }

    /// The prediction of the observed point.
    pub fn predict(&self, state: &State) -> Result<RadarFramePoint> {
        match &self.observed {
            ObservedPoint::Landmark(id) => self.geometry.landmark(state, *id),
            ObservedPoint::Past { clone, point } => self.geometry.past_point(state, clone, point),
        }
    }
}

impl MeasurementModel for PointInRadarFrame {
    fn name(&self) -> &str {
        "radar point"
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let predicted = self.predict(state)?;
        let mut lin = Linearization::new(3);
        for k in 0..3 {
            lin.residual[k] = self.measured[k] - predicted.point[k];
            lin.set_variance(k, self.sigma * self.sigma);
        }
        for block in predicted.blocks() {
            let j = predicted.jacobian(block);
            lin.set_jacobian(block, 0, &j);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}
