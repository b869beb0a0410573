//! The scan's Doppler velocities compressed into one measurement of the radar's velocity,
//! with the errors-in-variables attenuation of noisy directions in its prediction
//! (docs/rio-models.md, "Bias-compensated Doppler update").

use super::doppler::{radar_velocity, DopplerPoint, RadarVelocity};
use super::{check_sigma, PointNoise, RadarExtrinsics, DEFAULT_GATE_PROBABILITY};
use eskf::{BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, So3, State};
use nalgebra::{Matrix3, Matrix6, SymmetricEigen, Vector3};
use sensors::imu::ImuBlocks;
use sensors::RadarPoint;

const NAME: &str = "radar ego-velocity";

/// The radar velocity `v_R` (radar frame) as a scan's static points measure it, with the
/// attenuation that noisy directions cause modelled rather than corrected:
///
/// ```text
/// z = Λ⁻¹ b = (I − A) v_R + n,   n ~ N(0, Λ⁻¹),   v_R = R_IRᵀ (R_WIᵀ v_W + (ω̃ − b_g) × t_IR)
/// Λ = Σ ũ_i ũ_iᵀ / σ_i²,   b = −Σ ũ_i d_i / σ_i²,   A = Λ⁻¹ S,   S = Σ Σ_u,i / σ_i²
/// σ_i² = σ_d² + v̂_Rᵀ Σ_u,i v̂_R,   Σ_u,i = (I − ũ ũᵀ) Σ_r,i (I − ũ ũᵀ) / |r_i|²
/// ```
///
/// `z` is the weighted least-squares solution of the Doppler equations `d_i = −u_iᵀ v_R`
/// (eq. 7) of all points: with exact directions, the per-point update of
/// [`DopplerVelocity`](super::DopplerVelocity) compressed into one 3-vector. With noisy
/// directions `ũ_i = u_i + e_i` (`E[e eᵀ] = Σ_u,i`) the normal matrix is too large by `S`
/// on average, and `E[z] = Λ⁻¹ (Λ − S) v_R = (I − A) v_R`: the classic errors-in-variables
/// attenuation, strongest in the direction the scan spans least (elevation for a radar
/// with a 30° vertical field of view and 3° elevation noise, where `A` reaches about 0.2).
/// The model predicts that attenuated value, `h(x) = (I − A) v_R(x)`, so the measurement
/// is a function of the scan alone and its sensitivity to the state is the true one.
/// (Correcting `z` by `A v̂_R` at the prior instead would feed a fraction `A` of the
/// prior's error back as if it were new information, which makes the filter
/// overconfident along the weak direction.) The weights `σ_i²` are evaluated at the
/// prior's radar velocity `v̂_R` and, like `A`, are constants of the update.
/// Jacobians (docs/rio-models.md, "Ego-velocity update"), each times `(I − A)`:
///
/// ```text
/// ∂v_R/∂v = R_IRᵀ R_WIᵀ    ∂v_R/∂θ = R_IRᵀ [R_WIᵀ v_W]×    ∂v_R/∂b_g = R_IRᵀ [t_IR]×
/// ∂v_R/∂t = R_IRᵀ [ω̃ − b_g]×    ∂v_R/∂R_IR = [v_R]×
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct EgoVelocity {
    pub velocity: BlockId<Vector3<f64>>,
    pub orientation: BlockId<So3>,
    pub gyro_bias: BlockId<Vector3<f64>>,
    pub extrinsics: RadarExtrinsics,
    /// `ω̃`: the gyroscope reading at the scan time (IMU frame), rad/s.
    pub gyro: Vector3<f64>,
    /// The scan's least-squares radar velocity `z`, radar frame, m/s (attenuated).
    pub measured: Vector3<f64>,
    /// Its covariance `R = max(1, s²) Λ⁻¹ + u² (A v̂_R)(A v̂_R)ᵀ`, `u` the unmodelled share of
    /// the attenuation ([`EgoVelocityNoise::unmodelled_attenuation`]); the Doppler stage adds
    /// [`EgoVelocity::second_order_noise`].
    pub covariance: Matrix3<f64>,
    /// `s²`: the scan's weighted residual variance over what its noise model predicts.
    pub scatter: f64,
    /// The errors-in-variables attenuation `A = Λ⁻¹ S` (zero for exact directions).
    pub attenuation: Matrix3<f64>,
    /// Chi-squared probability of the gate on the whole 3-vector.
    probability: f64,
    /// The radar time offset, when estimated (docs/rio-models.md, "Radar time offset").
    pub time_offset: Option<TimeShift>,
}

crate::models::gated_model!(EgoVelocity);

/// How the prediction moves with the radar time offset `δt`: the scan was processed at
/// the offset `processed_at`; at another `δt` the radar velocity is, to first order,
/// `v_R + (δt − processed_at) rate`, with `rate = dv_R/dt` at the scan (a constant of
/// the update, like `A`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeShift {
    pub block: BlockId<f64>,
    /// s.
    pub processed_at: f64,
    /// `dv_R/dt`, radar frame, m/s².
    pub rate: Vector3<f64>,
}

/// One Doppler equation `d = −uᵀ v_R` of the fit: its regressor `u` (radar frame), the
/// covariance of that regressor's error (weights and, for measured directions, the
/// attenuation), and the Doppler, m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DopplerRow {
    pub direction: Vector3<f64>,
    pub covariance: Matrix3<f64>,
    pub doppler: f64,
}

/// The noise model behind an [`EgoVelocity`] measurement (docs/rio-models.md, "Radar
/// noise from the data").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EgoVelocityNoise {
    /// Doppler σ of the weights, m/s.
    pub doppler_sigma: f64,
    /// Detection noise whose direction term weights the points.
    pub point_noise: PointNoise,
    /// `κ`: the true direction-noise variance over `point_noise`'s, for the attenuation
    /// (1: `point_noise` is the truth; 0: exact directions).
    pub direction_scale: f64,
    /// The attenuation beyond `A`, as a fraction of it: the radar's directions are noisier
    /// than `κ` models (doppler::noise_level caps it where the first-order attenuation
    /// stops holding). The measurement's covariance carries it, `+ u² (A v̂)(A v̂)ᵀ`
    /// (docs/rio-models.md, "Radar noise from the data"); 0: none.
    pub unmodelled_attenuation: f64,
    /// The fraction of a static point's residual variance left by the selection of the
    /// points (1: none; doppler::static_points::clipped_variance for a clip).
    pub kept_variance: f64,
}

impl EgoVelocityNoise {
    /// The configured noise taken as the truth, points not clipped.
    pub fn configured(doppler_sigma: f64, point_noise: PointNoise) -> Self {
        EgoVelocityNoise {
            doppler_sigma,
            point_noise,
            direction_scale: 1.0,
            unmodelled_attenuation: 0.0,
            kept_variance: 1.0,
        }
    }
}

impl EgoVelocity {
    /// [`EgoVelocity::from_points_with`] with the configured noise taken as the truth.
    pub fn from_points<'a>(
        state: &State,
        imu: &ImuBlocks,
        extrinsics: RadarExtrinsics,
        gyro: Vector3<f64>,
        points: impl IntoIterator<Item = &'a RadarPoint>,
        sigma: f64,
        point_noise: &PointNoise,
    ) -> Result<Self> {
        Self::from_points_with(state, imu, extrinsics, gyro, points, &EgoVelocityNoise::configured(sigma, *point_noise))
    }

    /// The measurement from `points` (static, radar frame), weighted at the radar velocity
    /// of `state` by `noise`. Its covariance is the scan's own: `R = max(1, s²) Λ⁻¹`, with
    /// `s²` the weighted residual variance of the fit over its `n − 3` degrees of freedom
    /// (the noise model is a floor, never an upper bound). Fails for fewer than four
    /// points, points that do not span three directions, degenerate or non-finite points,
    /// or a non-positive `sigma`.
    pub fn from_points_with<'a>(
        state: &State,
        imu: &ImuBlocks,
        extrinsics: RadarExtrinsics,
        gyro: Vector3<f64>,
        points: impl IntoIterator<Item = &'a RadarPoint>,
        noise: &EgoVelocityNoise,
    ) -> Result<Self> {
        let rows = points
            .into_iter()
            .map(|p| {
                let point = DopplerPoint::new(&p.position, p.doppler)?;
                let covariance = direction_covariance(&p.position, &noise.point_noise)?;
                Ok(DopplerRow { direction: point.direction, covariance, doppler: p.doppler })
            })
            .collect::<Result<Vec<_>>>()?;
        Self::from_rows(state, imu, extrinsics, gyro, &rows, noise)
    }

    /// The measurement from Doppler rows whose regressors are given: the measured unit
    /// directions ([`EgoVelocity::from_points_with`]), or their expected true directions
    /// (doppler::direction_prior, with `noise.direction_scale` 0: nothing left to
    /// attenuate). Fails as [`EgoVelocity::from_points_with`].
    pub fn from_rows(
        state: &State,
        imu: &ImuBlocks,
        extrinsics: RadarExtrinsics,
        gyro: Vector3<f64>,
        rows: &[DopplerRow],
        noise: &EgoVelocityNoise,
    ) -> Result<Self> {
        let sigma = noise.doppler_sigma;
        check_sigma(NAME, "doppler sigma", sigma)?;
        if !gyro.iter().all(|w| w.is_finite()) {
            return Err(FilterError::model(NAME, format!("gyroscope reading {gyro:?} is not finite")));
        }
        let v_hat = radar_velocity(state, imu.velocity, imu.orientation, imu.gyro_bias, &extrinsics, &gyro)?;
        let (mut info, mut spurious, mut rhs) = (Matrix3::zeros(), Matrix3::zeros(), Vector3::zeros());
        let mut weighted = Vec::with_capacity(rows.len());
        for row in rows {
            let (u, sigma_u) = (row.direction, row.covariance);
            let weight = 1.0 / (sigma * sigma + (v_hat.transpose() * sigma_u * v_hat)[(0, 0)]);
            if !(weight.is_finite() && u.iter().all(|c| c.is_finite()) && row.doppler.is_finite()) {
                return Err(FilterError::model(NAME, format!("row {row:?} is not finite")));
            }
            info += u * u.transpose() * weight;
            spurious += sigma_u * (weight * noise.direction_scale);
            rhs -= u * (row.doppler * weight);
            weighted.push((u, row.doppler, weight));
        }
        let n = weighted.len();
        if n < 4 {
            return Err(FilterError::model(
                NAME,
                format!("{n} points: at least 4 are needed for a 3D velocity and its scatter"),
            ));
        }
        let eig = SymmetricEigen::new(info);
        let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
        if lo.is_nan() || lo <= 1e-9 * hi.max(1e-300) {
            return Err(FilterError::model(NAME, format!("{n} points do not span three directions")));
        }
        let inverse =
            eig.eigenvectors * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l)) * eig.eigenvectors.transpose();
        let inverse = 0.5 * (inverse + inverse.transpose());
        let measured = inverse * rhs;
        let scatter = residual_variance_ratio(&weighted, &measured) / noise.kept_variance;
        let attenuation = inverse * spurious;
        // What the attenuation misses, `u A v̂`, is noise to the update.
        let missed = attenuation * v_hat * noise.unmodelled_attenuation;
        let unmodelled = missed * missed.transpose();
        Ok(EgoVelocity {
            velocity: imu.velocity,
            orientation: imu.orientation,
            gyro_bias: imu.gyro_bias,
            extrinsics,
            gyro,
            measured,
            covariance: inverse * scatter.max(1.0) + unmodelled,
            attenuation,
            scatter,
            probability: DEFAULT_GATE_PROBABILITY,
            time_offset: None,
        })
    }

    /// The radar velocity the filter predicts for this scan, `v_R(x̂)` (not attenuated),
    /// and its covariance `J P Jᵀ` under the filter's covariance, radar frame. The Doppler
    /// residuals about it measure the radar's noise plus this covariance, and nothing of
    /// the scan's own fit (doppler::noise_level).
    pub fn predicted(&self, filter: &mut eskf::Filter) -> Result<(Vector3<f64>, Matrix3<f64>)> {
        let state = filter.state();
        let v =
            RadarVelocity::at(state, self.velocity, self.orientation, self.gyro_bias, &self.extrinsics, &self.gyro)?;
        let mut lin = Linearization::new(3);
        lin.set_jacobian(self.extrinsics.rotation, 0, &v.d_rotation);
        self.set_other_jacobians(&mut lin, 0, &v);
        let covariance = filter.prediction_covariance(&lin)?;
        Ok((v.value, Matrix3::from_fn(|i, j| covariance[(i, j)])))
    }

    /// The covariance the prediction's second-order terms in the extrinsic rotation add
    /// under the filter's covariance ([`super::second_order`]): `(I − A) C₂ (I − A)ᵀ`. Add
    /// it to the measurement's covariance where the calibration may be far off.
    pub fn second_order_noise(&self, filter: &mut eskf::Filter) -> Result<Matrix3<f64>> {
        let state = filter.state();
        let v =
            RadarVelocity::at(state, self.velocity, self.orientation, self.gyro_bias, &self.extrinsics, &self.gyro)?;
        let mut lin = Linearization::new(6);
        lin.set_jacobian(self.extrinsics.rotation, 0, &Matrix3::identity());
        self.set_other_jacobians(&mut lin, 3, &v);
        let joint = filter.prediction_covariance(&lin)?;
        let joint = Matrix6::from_fn(|i, j| joint[(i, j)]);
        let kept = Matrix3::identity() - self.attenuation;
        Ok(kept * super::second_order::rotated_vector_covariance(&v.value, &joint) * kept.transpose())
    }

    /// The radar velocity's Jacobians in every block but the extrinsic rotation, in rows
    /// `row..row + 3` of `lin` (the time offset's where it is estimated).
    fn set_other_jacobians(&self, lin: &mut Linearization, row: usize, v: &RadarVelocity) {
        lin.set_jacobian(self.velocity, row, &v.d_velocity);
        lin.set_jacobian(self.orientation, row, &v.d_orientation);
        lin.set_jacobian(self.gyro_bias, row, &v.d_gyro_bias);
        lin.set_jacobian(self.extrinsics.translation, row, &v.d_translation);
        if let Some(shift) = &self.time_offset {
            lin.set_jacobian(shift.block, row, &shift.rate);
        }
    }

    /// The scan's radar velocity with the attenuation undone, `(I − A)⁻¹ z` (unbiased to
    /// first order; its covariance is larger than `R`). For reports and plots; the
    /// update uses `z` and the attenuated prediction. None if `I − A` is singular.
    pub fn compensated(&self) -> Option<Vector3<f64>> {
        (Matrix3::identity() - self.attenuation).try_inverse().map(|m| m * self.measured)
    }
}

/// `s² = Σ w_i (d_i + u_iᵀ z)² / (n − 3)` of `(u_i, d_i, w_i)` about the fit `z`.
fn residual_variance_ratio(points: &[(Vector3<f64>, f64, f64)], fit: &Vector3<f64>) -> f64 {
    let sum: f64 = points.iter().map(|(u, d, w)| w * (d + u.dot(fit)).powi(2)).sum();
    sum / (points.len() as f64 - 3.0)
}

/// `Σ_u = (I − u uᵀ) Σ_r (I − u uᵀ) / |r|²`: the covariance of the unit direction of a
/// detection at `position` (radar frame) whose position has the covariance of `noise`.
pub fn direction_covariance(position: &Vector3<f64>, noise: &PointNoise) -> Result<Matrix3<f64>> {
    let (range, u) = super::range_and_direction(position, NAME, "point")?;
    let tangent = Matrix3::identity() - u * u.transpose();
    Ok(tangent * noise.covariance(position)? * tangent / (range * range))
}

impl MeasurementModel for EgoVelocity {
    fn name(&self) -> &str {
        NAME
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let v =
            RadarVelocity::at(state, self.velocity, self.orientation, self.gyro_bias, &self.extrinsics, &self.gyro)?;
        let kept = Matrix3::identity() - self.attenuation;
        let mut lin = Linearization::new(3);
        let mut predicted = v.value;
        if let Some(shift) = &self.time_offset {
            predicted += shift.rate * (state.get(shift.block)? - shift.processed_at);
            lin.set_jacobian(shift.block, 0, &(kept * shift.rate));
        }
        lin.residual.copy_from_slice((self.measured - kept * predicted).as_slice());
        lin.set_jacobian(self.velocity, 0, &(kept * v.d_velocity));
        lin.set_jacobian(self.orientation, 0, &(kept * v.d_orientation));
        lin.set_jacobian(self.gyro_bias, 0, &(kept * v.d_gyro_bias));
        lin.set_jacobian(self.extrinsics.translation, 0, &(kept * v.d_translation));
        lin.set_jacobian(self.extrinsics.rotation, 0, &(kept * v.d_rotation));
        lin.set_noise_block(0, &self.covariance);
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::Whole { probability: self.probability }
    }
}
