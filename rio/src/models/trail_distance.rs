//! The range of a past trail point seen from the current pose (paper eqs. 3 and 5).

use super::{check_sigma, range_and_direction, PointNoise, PoseBlocks, RadarExtrinsics, DEFAULT_GATE_PROBABILITY};
use eskf::so3::hat;
use eskf::{CloneEntry, FilterError, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix1x3, Matrix3, Vector3};

const NAME: &str = "radar trail distance";

/// A past point of a trail and the measured range of its match in the current scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailObservation {
    /// The clone of the pose at which the past point was observed.
    pub clone: PoseBlocks,
    /// `r_p`: the past point in the radar frame of that time, m.
    pub past_point: Vector3<f64>,
    /// `d`: the measured range of the matched current point, m.
    pub range: f64,
    /// Observations with the same `detection` share one measured range (one current
    /// detection matched to a trail with several past points): their range errors are
    /// the same error, so those rows get a common noise term and are gated together.
    pub detection: usize,
}

impl TrailObservation {
    /// `clone` must come from a FIFO cloning `[position, orientation]`.
    pub fn new(clone: &CloneEntry, past_point: Vector3<f64>, range: f64) -> Result<Self> {
        Ok(TrailObservation { clone: PoseBlocks::of_clone(clone)?, past_point, range, detection: 0 })
    }

    /// The same observation, tagged with the index of the current detection it uses.
    pub fn of_detection(self, detection: usize) -> Self {
        TrailObservation { detection, ..self }
    }
}

/// Ranges of past trail points re-predicted in the current radar frame (eqs. 3, 5),
/// one row per observation:
///
/// ```text
/// p = R_IRᵀ ( R_WIᵀ ( p_c + R_c (t_IR + R_IR r_p) − p_WI ) − t_IR ),   d = |p| + n
/// ```
///
/// with the clone pose `(p_c, R_c)` of the time the past point `r_p` was seen. Both the
/// current range and the past point are noisy: the row's variance is
/// `σ_range² + J_p Σ_p J_pᵀ` with `J_p = ∂h/∂r_p` and `Σ_p` from [`PointNoise`]. Rows
/// that use the same current detection (`TrailObservation::detection`, consecutive)
/// share its range error: their noise block is `σ_range² 11ᵀ + diag(J_p Σ_p J_pᵀ)`, and
/// they are gated as one group.
///
/// `|R_IRᵀ y| = |y|`, so the model works with `y = R_WIᵀ(w − p_WI) − t_IR` in the IMU
/// frame, `n = y/|y|`, `w = p_c + R_c m`, `m = t_IR + R_IR r_p` (docs/rio-models.md):
///
/// ```text
/// H_p = −nᵀ R_WIᵀ         H_θ = nᵀ [R_WIᵀ (w − p_WI)]×
/// H_pc = nᵀ R_WIᵀ         H_θc = −nᵀ R_WIᵀ R_c [m]×
/// H_t = nᵀ (R_WIᵀ R_c − I)       J_p = nᵀ R_WIᵀ R_c R_IR       H_RIR = −J_p [r_p]×
/// ```
///
/// Rows may use different clones, and a "clone" may be the current pose itself (the
/// Jacobians of a shared block are summed).
#[derive(Clone, Debug, PartialEq)]
pub struct TrailDistance {
    /// The current pose.
    pub pose: PoseBlocks,
    pub extrinsics: RadarExtrinsics,
    /// σ of the current range, m.
    pub range_sigma: f64,
    /// Covariance of the past point `r_p` (radar frame).
    pub past_point_noise: PointNoise,
    /// Chi-squared probability of the per-observation gate.
    probability: f64,
    observations: Vec<TrailObservation>,
}

crate::models::gated_model!(TrailDistance);

impl TrailDistance {
    /// Fails if `range_sigma` is not positive or an observation is not finite.
    pub fn new(
        pose: PoseBlocks,
        extrinsics: RadarExtrinsics,
        observations: Vec<TrailObservation>,
        range_sigma: f64,
        past_point_noise: PointNoise,
    ) -> Result<Self> {
        check_sigma(NAME, "range sigma", range_sigma)?;
        if let Some(i) =
            observations.iter().position(|o| !(o.range.is_finite() && o.past_point.iter().all(|x| x.is_finite())))
        {
            return Err(FilterError::model(NAME, format!("observation {i} is not finite")));
        }
        Ok(TrailDistance {
            pose,
            extrinsics,
            range_sigma,
            past_point_noise,
            probability: DEFAULT_GATE_PROBABILITY,
            observations,
        })
    }

    /// The observations, in row order.
    pub fn observations(&self) -> &[TrailObservation] {
        &self.observations
    }
}

impl MeasurementModel for TrailDistance {
    fn name(&self) -> &str {
        NAME
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let (p_wi, r_wi) = self.pose.read(state)?;
        let (t_ir, r_ir) = self.extrinsics.read_matrices(state)?;
        let r_iw = r_wi.transpose();
        let range_variance = self.range_sigma * self.range_sigma;

        let mut lin = Linearization::new(self.observations.len());
        // Consecutive rows of one detection form one gating group with a shared range error.
        lin.groups.clear();
        for (i, obs) in self.observations.iter().enumerate() {
            match i.checked_sub(1).map(|j| self.observations[j].detection) {
                Some(prev) if prev == obs.detection => *lin.groups.last_mut().expect("group started") += 1,
                _ => lin.groups.push(1),
            }
        }
        let mut first = 0;
        let mut shared = Vec::with_capacity(lin.groups.len());
        for &len in &lin.groups {
            shared.push((first, len));
            first += len;
        }
        for (i, obs) in self.observations.iter().enumerate() {
            let (p_c, r_c) = obs.clone.read(state)?;
            let m = t_ir + r_ir * obs.past_point; // IMU frame at the clone
            let a = r_iw * (p_c + r_c * m - p_wi); // current IMU frame
            let (range, n) = range_and_direction(&(a - t_ir), NAME, "predicted point")?;
            let n_w: Matrix1x3<f64> = n.transpose() * r_iw; // nᵀ R_WIᵀ
            let n_c: Matrix1x3<f64> = n_w * r_c; // nᵀ R_WIᵀ R_c
            let j_past: Matrix1x3<f64> = n_c * r_ir;

            lin.residual[i] = obs.range - range;
            let (h_p, h_theta) = (-n_w, n.transpose() * hat(&a));
            let (h_pc, h_theta_c) = (n_w, -n_c * hat(&m));
            // A row whose clone is the current pose reads each block twice: sum the terms.
            if obs.clone.position == self.pose.position {
                lin.set_jacobian(self.pose.position, i, &(h_p + h_pc));
            } else {
                lin.set_jacobian(self.pose.position, i, &h_p);
                lin.set_jacobian(obs.clone.position, i, &h_pc);
            }
            if obs.clone.orientation == self.pose.orientation {
                lin.set_jacobian(self.pose.orientation, i, &(h_theta + h_theta_c));
            } else {
                lin.set_jacobian(self.pose.orientation, i, &h_theta);
                lin.set_jacobian(obs.clone.orientation, i, &h_theta_c);
            }
            lin.set_jacobian(self.extrinsics.translation, i, &(n_c - n.transpose()));
            lin.set_jacobian(self.extrinsics.rotation, i, &(-j_past * hat(&obs.past_point)));

            let sigma_past: Matrix3<f64> = self.past_point_noise.covariance(&obs.past_point)?;
            let past_variance = (j_past * sigma_past * j_past.transpose())[(0, 0)];
            lin.set_variance(i, range_variance + past_variance);
        }
        // The range error of a detection is common to its rows: σ_d² also off the
        // diagonal of the group's block (the noise stays diagonal when no group shares).
        for (start, len) in shared.into_iter().filter(|(_, len)| *len > 1) {
            let mut block = nalgebra::DMatrix::from_element(len, len, range_variance);
            for k in 0..len {
                block[(k, k)] = match &lin.noise {
                    eskf::Noise::Diagonal(v) => v[start + k],
                    eskf::Noise::Full(m) => m[(start + k, start + k)],
                };
            }
            lin.set_noise_block(start, &block);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}
