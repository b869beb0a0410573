//! The Doppler velocity of each point of the current scan (paper eq. 7).

use super::PointNoise;
use super::{check_sigma, range_and_direction, RadarExtrinsics, DEFAULT_GATE_PROBABILITY};
use eskf::so3::hat;
use eskf::{BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, So3, State};
use nalgebra::{Matrix1x3, Matrix3, Vector3};
use sensors::imu::ImuBlocks;
use sensors::RadarPoint;

const NAME: &str = "radar doppler";

/// One current-scan detection used for its Doppler velocity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DopplerPoint {
    /// `u = r/|r|`: the unit direction of the detection, radar frame.
    pub direction: Vector3<f64>,
    /// Measured Doppler velocity, m/s, positive when the range grows.
    pub doppler: f64,
    /// The detection's position (radar frame, m), for its direction noise.
    pub position: Vector3<f64>,
}

impl DopplerPoint {
    /// Fails for a point closer than [`MIN_RANGE`](super::MIN_RANGE) (no direction) or non-finite input.
    pub fn new(position: &Vector3<f64>, doppler: f64) -> Result<Self> {
        let (_, direction) = range_and_direction(position, NAME, "point")?;
        if !doppler.is_finite() {
            return Err(FilterError::model(NAME, format!("doppler {doppler} is not finite")));
        }
        Ok(DopplerPoint { direction, doppler, position: *position })
    }
}

/// Doppler velocities of static points (paper eq. 7), one row per point:
///
/// ```text
/// d_i = −u_iᵀ v_R + n_i,   n_i ~ N(0, σ²),   u_i = r_i/|r_i|
/// v_R = R_IRᵀ (R_WIᵀ v_W + (ω̃ − b_g) × t_IR)
/// ```
///
/// `v_R` is the radar's velocity in its own frame: the IMU velocity plus the lever-arm
/// term of the rotation rate. The paper writes eq. 7 with `+rᵀ/|r|` and a sign
/// convention for the Doppler that is the opposite of ours (docs/conventions.md:
/// positive when the range grows). Jacobians (docs/rio-models.md):
///
/// ```text
/// H_v = −uᵀ R_IRᵀ R_WIᵀ            H_θ = −uᵀ R_IRᵀ [R_WIᵀ v_W]×     H_bg = −uᵀ R_IRᵀ [t_IR]×
/// H_t = −uᵀ R_IRᵀ [ω̃ − b_g]×       H_RIR = −uᵀ [v_R]×
/// ```
///
/// Points must be static: the caller removes movers (RANSAC) before building the model.
#[derive(Clone, Debug, PartialEq)]
pub struct DopplerVelocity {
    /// `v_W`, m/s.
    pub velocity: BlockId<Vector3<f64>>,
    /// `R_WI`.
    pub orientation: BlockId<So3>,
    /// `b_g`, rad/s.
    pub gyro_bias: BlockId<Vector3<f64>>,
    pub extrinsics: RadarExtrinsics,
    /// `ω̃`: the gyroscope reading at the scan time (IMU frame), rad/s.
    pub gyro: Vector3<f64>,
    /// Doppler noise σ, m/s.
    pub sigma: f64,
    /// Chi-squared probability of the per-point gate.
    probability: f64,
    /// Noise of the detections' positions. When set, each row's variance also carries
    /// the error of its direction: `σ² + g Σ_r gᵀ` with `g = ∂h/∂r = −v_Rᵀ (I − u uᵀ)/|r|`
    /// (the direction is a noisy regressor, not a known constant). None: `σ²` only.
    pub point_noise: Option<PointNoise>,
    points: Vec<DopplerPoint>,
}

crate::models::gated_model!(DopplerVelocity);

impl DopplerVelocity {
    /// A model over `points` (radar frame) with Doppler noise `sigma` (m/s) and the default
    /// per-point gate. Fails if a point is degenerate (closer than
    /// [`MIN_RANGE`](super::MIN_RANGE)) or non-finite, or if `sigma` is not positive:
    /// remove such points first.
    pub fn new<'a>(
        imu: &ImuBlocks,
        extrinsics: RadarExtrinsics,
        gyro: Vector3<f64>,
        points: impl IntoIterator<Item = &'a RadarPoint>,
        sigma: f64,
    ) -> Result<Self> {
        check_sigma(NAME, "doppler sigma", sigma)?;
        if !gyro.iter().all(|w| w.is_finite()) {
            return Err(FilterError::model(NAME, format!("gyroscope reading {gyro:?} is not finite")));
        }
        let points = points.into_iter().map(|p| DopplerPoint::new(&p.position, p.doppler)).collect::<Result<_>>()?;
        Ok(DopplerVelocity {
            velocity: imu.velocity,
            orientation: imu.orientation,
            gyro_bias: imu.gyro_bias,
            extrinsics,
            gyro,
            sigma,
            probability: DEFAULT_GATE_PROBABILITY,
            point_noise: None,
            points,
        })
    }

    /// The points, in row order.
    pub fn points(&self) -> &[DopplerPoint] {
        &self.points
    }

    /// `v_R`, the radar's velocity in its own frame, at `state`.
    pub fn radar_velocity(&self, state: &State) -> Result<Vector3<f64>> {
        radar_velocity(state, self.velocity, self.orientation, self.gyro_bias, &self.extrinsics, &self.gyro)
    }
}

/// `v_R = R_IRᵀ (R_WIᵀ v_W + (ω̃ − b_g) × t_IR)`: the radar's velocity in its own frame,
/// from the IMU blocks, the extrinsics and the gyroscope reading `gyro` (IMU frame).
pub fn radar_velocity(
    state: &State,
    velocity: BlockId<Vector3<f64>>,
    orientation: BlockId<So3>,
    gyro_bias: BlockId<Vector3<f64>>,
    extrinsics: &RadarExtrinsics,
    gyro: &Vector3<f64>,
) -> Result<Vector3<f64>> {
    Ok(RadarVelocity::at(state, velocity, orientation, gyro_bias, extrinsics, gyro)?.value)
}

/// `v_R` and its Jacobians (docs/rio-models.md), shared by the per-point Doppler rows
/// (each `−uᵀ` times these) and the ego-velocity measurement (these themselves):
///
/// ```text
/// ∂v_R/∂δv = R_IRᵀ R_WIᵀ   ∂v_R/∂δθ = R_IRᵀ [R_WIᵀ v_W]×   ∂v_R/∂δb_g = R_IRᵀ [t_IR]×
/// ∂v_R/∂δt = R_IRᵀ [ω̃ − b_g]×   ∂v_R/∂δR_IR = [v_R]×
/// ```
pub(crate) struct RadarVelocity {
    pub value: Vector3<f64>,
    pub d_velocity: Matrix3<f64>,
    pub d_orientation: Matrix3<f64>,
    pub d_gyro_bias: Matrix3<f64>,
    pub d_translation: Matrix3<f64>,
    pub d_rotation: Matrix3<f64>,
}

impl RadarVelocity {
    pub(crate) fn at(
        state: &State,
        velocity: BlockId<Vector3<f64>>,
        orientation: BlockId<So3>,
        gyro_bias: BlockId<Vector3<f64>>,
        extrinsics: &RadarExtrinsics,
        gyro: &Vector3<f64>,
    ) -> Result<Self> {
        let v_w = *state.get(velocity)?;
        let r_wi = state.get(orientation)?.to_rotation_matrix().into_inner();
        let omega = gyro - state.get(gyro_bias)?;
        let (t_ir, r_ir) = extrinsics.read_matrices(state)?;
        let r_ri = r_ir.transpose();
        let v_body = r_wi.transpose() * v_w; // R_WIᵀ v_W
        let value = r_ri * (v_body + omega.cross(&t_ir));
        Ok(RadarVelocity {
            value,
            d_velocity: r_ri * r_wi.transpose(),
            d_orientation: r_ri * hat(&v_body),
            d_gyro_bias: r_ri * hat(&t_ir),
            d_translation: r_ri * hat(&omega),
            d_rotation: hat(&value),
        })
    }
}

impl MeasurementModel for DopplerVelocity {
    fn name(&self) -> &str {
        NAME
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let v =
            RadarVelocity::at(state, self.velocity, self.orientation, self.gyro_bias, &self.extrinsics, &self.gyro)?;
        let v_radar = v.value;
        let variance = self.sigma * self.sigma;

        let mut lin = Linearization::with_groups_of(self.points.len(), 1);
        for (i, point) in self.points.iter().enumerate() {
            let u = point.direction;
            let a: Matrix1x3<f64> = -u.transpose();
            lin.residual[i] = point.doppler + u.dot(&v_radar);
            lin.set_jacobian(self.velocity, i, &(a * v.d_velocity));
            lin.set_jacobian(self.orientation, i, &(a * v.d_orientation));
            lin.set_jacobian(self.gyro_bias, i, &(a * v.d_gyro_bias));
            lin.set_jacobian(self.extrinsics.translation, i, &(a * v.d_translation));
            lin.set_jacobian(self.extrinsics.rotation, i, &(a * v.d_rotation));
            let direction_variance = match &self.point_noise {
                Some(noise) => {
                    let range = point.position.norm();
                    let g: Matrix1x3<f64> =
                        -v_radar.transpose() * (nalgebra::Matrix3::identity() - u * u.transpose()) / range;
                    (g * noise.covariance(&point.position)? * g.transpose())[(0, 0)]
                }
                None => 0.0,
            };
            lin.set_variance(i, variance + direction_variance);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}
