//! The range of a persistent landmark from the current radar (paper eqs. 4 and 6).

use super::{check_sigma, range_and_direction, PoseBlocks, RadarExtrinsics, DEFAULT_GATE_PROBABILITY};
use eskf::so3::hat;
use eskf::{BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix1x3, Vector3};

const NAME: &str = "radar landmark distance";

/// A landmark of the state and the measured range of its match in the current scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LandmarkObservation {
    /// `l`: the landmark's world position block.
    pub landmark: BlockId<Vector3<f64>>,
    /// `d`: the measured range, m.
    pub range: f64,
}

/// Ranges of persistent landmarks (eqs. 4, 6), one row per observation:
///
/// ```text
/// l' = R_IRᵀ ( R_WIᵀ (l − p_WI) − t_IR ),   d = |l'| + n,   n ~ N(0, σ²)
/// ```
///
/// `|l'| = |y|` with `y = R_WIᵀ (l − p_WI) − t_IR` (IMU frame), `n = y/|y|`:
///
/// ```text
/// H_l = nᵀ R_WIᵀ     H_p = −nᵀ R_WIᵀ     H_θ = nᵀ [R_WIᵀ (l − p_WI)]×     H_t = −nᵀ
/// ```
///
/// A range does not change when the radar frame rotates about its origin, so it does
/// not depend on `R_IR` at all: the model lists no Jacobian for it (the Jacobian
/// checker's undeclared-block test confirms the residual does not move).
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkDistance {
    /// The current pose.
    pub pose: PoseBlocks,
    pub extrinsics: RadarExtrinsics,
    /// σ of the measured range, m.
    pub range_sigma: f64,
    /// Chi-squared probability of the per-landmark gate.
    probability: f64,
    observations: Vec<LandmarkObservation>,
}

crate::models::gated_model!(LandmarkDistance);

impl LandmarkDistance {
    /// Fails if `range_sigma` is not positive or a range is not finite.
    pub fn new(
        pose: PoseBlocks,
        extrinsics: RadarExtrinsics,
        observations: Vec<LandmarkObservation>,
        range_sigma: f64,
    ) -> Result<Self> {
        check_sigma(NAME, "range sigma", range_sigma)?;
        if let Some(i) = observations.iter().position(|o| !o.range.is_finite()) {
            return Err(FilterError::model(NAME, format!("range of observation {i} is not finite")));
        }
        Ok(LandmarkDistance { pose, extrinsics, range_sigma, probability: DEFAULT_GATE_PROBABILITY, observations })
    }

    /// The observations, in row order.
    pub fn observations(&self) -> &[LandmarkObservation] {
        &self.observations
    }
}

impl MeasurementModel for LandmarkDistance {
    fn name(&self) -> &str {
        NAME
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let (p_wi, r_wi) = self.pose.read(state)?;
        let t_ir = *state.get(self.extrinsics.translation)?;
        let r_iw = r_wi.transpose();
        let variance = self.range_sigma * self.range_sigma;

        let mut lin = Linearization::with_groups_of(self.observations.len(), 1);
        for (i, obs) in self.observations.iter().enumerate() {
            let l = state.get(obs.landmark)?;
            let a = r_iw * (l - p_wi); // landmark in the current IMU frame
            let (range, n) = range_and_direction(&(a - t_ir), NAME, "predicted landmark")?;
            let n_w: Matrix1x3<f64> = n.transpose() * r_iw;
            lin.residual[i] = obs.range - range;
            lin.set_jacobian(obs.landmark, i, &n_w);
            lin.set_jacobian(self.pose.position, i, &-n_w);
            lin.set_jacobian(self.pose.orientation, i, &(n.transpose() * hat(&a)));
            lin.set_jacobian(self.extrinsics.translation, i, &-n.transpose());
            lin.set_variance(i, variance);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}
