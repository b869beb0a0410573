//! The scan's Doppler velocities compressed into one measurement of the radar's velocity,
//! with the errors-in-variables bias of noisy directions removed (docs/rio-models.md,
//! "Bias-compensated Doppler update").

use super::doppler::{radar_velocity, DopplerPoint, RadarVelocity};
use super::{check_sigma, PointNoise, RadarExtrinsics, DEFAULT_GATE_PROBABILITY};
use eskf::{BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, So3, State};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};
use sensors::imu::ImuBlocks;
use sensors::RadarPoint;

const NAME: &str = "radar ego-velocity";

/// The radar velocity `v_R` (radar frame) measured by a scan's static points:
///
/// ```text
/// z = v_R + n,   v_R = R_IRᵀ (R_WIᵀ v_W + (ω̃ − b_g) × t_IR)
/// ```
///
/// `z` solves the Doppler equations `d_i = −u_iᵀ v_R` (eq. 7) of all points in one
/// weighted least-squares problem. With exact directions that is the per-point update
/// of [`DopplerVelocity`](super::DopplerVelocity), compressed. With noisy directions
/// `ũ_i = u_i + e_i` (`E[e eᵀ] = Σ_u,i`) the normal matrix `Λ = Σ ũ ũᵀ / σ_i²` is too
/// large by `S = Σ Σ_u,i / σ_i²` on average, which shrinks the estimate towards zero in
/// the directions the scan spans least (elevation for a radar with a 30° vertical field
/// of view and 3° elevation noise): the classic errors-in-variables attenuation. The
/// bias-compensated least squares would solve with `Λ − S`; inverting that noisy,
/// weaker matrix per scan trades the bias for variance and a higher-order bias. The
/// filter knows the velocity well already, so the correction is evaluated at the
/// prior's radar velocity `v̂_R` instead, keeping the information `Λ`:
///
/// ```text
/// z = Λ⁻¹ (b + S v̂_R),   b = −Σ ũ_i d_i / σ_i²,   R = Λ⁻¹
/// σ_i² = σ_d² + v̂_Rᵀ Σ_u,i v̂_R,   Σ_u,i = (I − ũ ũᵀ) Σ_r,i (I − ũ ũᵀ) / |r_i|²
/// ```
///
/// (`E[b] = (E[Λ] − S) v_R`, so `E[z] = v_R` to first order in `v̂_R − v_R`). The weights
/// and the correction are fixed at the prior, so `z` is a constant of the update.
/// Jacobians of `h = v_R` (docs/rio-models.md):
///
/// ```text
/// H_v = R_IRᵀ R_WIᵀ    H_θ = R_IRᵀ [R_WIᵀ v_W]×    H_bg = R_IRᵀ [t_IR]×    H_t = R_IRᵀ [ω̃ − b_g]×    H_RIR = [v_R]×
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct EgoVelocity {
    pub velocity: BlockId<Vector3<f64>>,
    pub orientation: BlockId<So3>,
    pub gyro_bias: BlockId<Vector3<f64>>,
    pub extrinsics: RadarExtrinsics,
    /// `ω̃`: the gyroscope reading at the scan time (IMU frame), rad/s.
    pub gyro: Vector3<f64>,
    /// The measured radar velocity `z`, radar frame, m/s.
    pub measured: Vector3<f64>,
    /// Its covariance `R`.
    pub covariance: Matrix3<f64>,
    /// Chi-squared probability of the gate on the whole 3-vector.
    pub probability: f64,
}

/// What [`EgoVelocity::from_points`] compensated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Compensation {
    /// `z` without the compensation (the plain weighted least squares), m/s.
    pub uncompensated: Vector3<f64>,
}

impl EgoVelocity {
    /// The measurement from `points` (static, radar frame) with Doppler noise `sigma` and
    /// detection noise `point_noise`, weighted at the radar velocity of `state`. Fails for
    /// fewer than three points, points that do not span three directions, degenerate or
    /// non-finite points, or a non-positive `sigma`.
    pub fn from_points<'a>(
        state: &State,
        imu: &ImuBlocks,
        extrinsics: RadarExtrinsics,
        gyro: Vector3<f64>,
        points: impl IntoIterator<Item = &'a RadarPoint>,
        sigma: f64,
        point_noise: &PointNoise,
    ) -> Result<(Self, Compensation)> {
        check_sigma(NAME, "doppler sigma", sigma)?;
        if !gyro.iter().all(|w| w.is_finite()) {
            return Err(FilterError::model(NAME, format!("gyroscope reading {gyro:?} is not finite")));
        }
        let v_hat = radar_velocity(state, imu.velocity, imu.orientation, imu.gyro_bias, &extrinsics, &gyro)?;
        let (mut info, mut spurious, mut rhs) = (Matrix3::zeros(), Matrix3::zeros(), Vector3::zeros());
        let mut n = 0;
        for p in points {
            let point = DopplerPoint::new(&p.position, p.doppler)?;
            let u = point.direction;
            let sigma_u = direction_covariance(&p.position, point_noise)?;
            let weight = 1.0 / (sigma * sigma + (v_hat.transpose() * sigma_u * v_hat)[(0, 0)]);
            info += u * u.transpose() * weight;
            spurious += sigma_u * weight;
            rhs -= u * (point.doppler * weight);
            n += 1;
        }
        if n < 3 {
            return Err(FilterError::model(NAME, format!("{n} points: at least 3 are needed for a 3D velocity")));
        }
        let eig = SymmetricEigen::new(info);
        let (lo, hi) = (eig.eigenvalues.min(), eig.eigenvalues.max());
        if lo.is_nan() || lo <= 1e-9 * hi.max(1e-300) {
            return Err(FilterError::model(NAME, format!("{n} points do not span three directions")));
        }
        let covariance =
            eig.eigenvectors * Matrix3::from_diagonal(&eig.eigenvalues.map(|l| 1.0 / l)) * eig.eigenvectors.transpose();
        let covariance = 0.5 * (covariance + covariance.transpose());
        let uncompensated = covariance * rhs;
        let measured = uncompensated + covariance * spurious * v_hat;
        let model = EgoVelocity {
            velocity: imu.velocity,
            orientation: imu.orientation,
            gyro_bias: imu.gyro_bias,
            extrinsics,
            gyro,
            measured,
            covariance,
            probability: DEFAULT_GATE_PROBABILITY,
        };
        Ok((model, Compensation { uncompensated }))
    }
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
        let mut lin = Linearization::new(3);
        lin.residual.copy_from_slice((self.measured - v.value).as_slice());
        lin.set_jacobian(self.velocity, 0, &v.d_velocity);
        lin.set_jacobian(self.orientation, 0, &v.d_orientation);
        lin.set_jacobian(self.gyro_bias, 0, &v.d_gyro_bias);
        lin.set_jacobian(self.extrinsics.translation, 0, &v.d_translation);
        lin.set_jacobian(self.extrinsics.rotation, 0, &v.d_rotation);
        lin.set_noise_block(0, &self.covariance);
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::Whole { probability: self.probability }
    }
}
