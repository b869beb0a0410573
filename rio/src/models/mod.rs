//! The radar measurement models of Michalczyk et al. (2023), section III, as
//! framework [`MeasurementModel`](eskf::MeasurementModel)s. docs/rio-models.md has
//! the equations and every Jacobian written out.
//!
//! | file | concept |
//! |---|---|
//! | [`extrinsics`] | the radar-to-IMU calibration blocks `T_IR`, estimated or fixed |
//! | [`doppler`] | Doppler velocity of each current point (eq. 7) |
//! | [`ego_velocity`] | the same points as one bias-compensated radar-velocity measurement |
//! | [`trail_distance`] | range of a past trail point seen from the current pose (eqs. 3, 5) |
//! | [`landmark_distance`] | range of a persistent landmark (eqs. 4, 6) |
//! | [`landmark_init`] | a landmark's world position, Jacobians and noise from one detection |
//! | [`radar_geometry`] | a landmark or past point predicted into the current radar frame, with Jacobians |
//!
//! This file holds what they share: the pose handles, the point covariance from
//! range/azimuth/elevation sigmas, and the guard against degenerate (zero-range) points.

pub mod doppler;
pub mod ego_velocity;
pub mod extrinsics;
pub mod landmark_distance;
pub mod landmark_init;
pub mod radar_geometry;
pub mod second_order;
pub mod trail_distance;

pub use doppler::{DopplerPoint, DopplerVelocity};
pub use ego_velocity::{direction_covariance, DopplerRow, EgoVelocity, EgoVelocityNoise, TimeShift};
pub use extrinsics::{Calibration, RadarExtrinsics};
pub use landmark_distance::{LandmarkDistance, LandmarkObservation};
pub use landmark_init::{initialize_landmark, LandmarkInit};
pub use radar_geometry::{ObservedPoint, PointInRadarFrame, RadarFramePoint, RadarGeometry};
pub use trail_distance::{TrailDistance, TrailObservation};

use eskf::{BlockId, CloneEntry, FilterError, Result, So3, State};
use nalgebra::{Matrix3, Vector3};
use sensors::imu::ImuBlocks;

/// Points closer to the sensor than this (m) have no usable direction: models
/// reject them with an error instead of dividing by a vanishing range. Radars
/// see nothing this close (the usable field of view starts at a few decimetres).
pub const MIN_RANGE: f64 = 1e-3;

/// Default chi-squared probability of the per-point gate.
pub const DEFAULT_GATE_PROBABILITY: f64 = 0.99;

/// `gated(probability)` for a model with a private `probability` field: the model is
/// built with its gate in one expression, and a probability outside `(0, 1]` is an error
/// there, not an open gate at the update.
macro_rules! gated_model {
    ($model:ty) => {
        impl $model {
            /// The same model, gated at `probability` (default
            /// [`DEFAULT_GATE_PROBABILITY`](crate::models::DEFAULT_GATE_PROBABILITY)); an
            /// error unless it is in `(0, 1]`.
            pub fn gated(self, probability: f64) -> eskf::Result<Self> {
                eskf::Gating::whole(probability)?;
                Ok(Self { probability, ..self })
            }

            /// The probability of its chi-squared gate.
            pub fn gate_probability(&self) -> f64 {
                self.probability
            }
        }
    };
}
pub(crate) use gated_model;

/// Handles of a pose: a world position and the orientation `R_WI`, either the
/// current IMU pose or a stochastic clone of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PoseBlocks {
    /// `p_WI`, m.
    pub position: BlockId<Vector3<f64>>,
    /// `R_WI`.
    pub orientation: BlockId<So3>,
}

impl PoseBlocks {
    /// The current IMU pose.
    pub fn of_imu(imu: &ImuBlocks) -> Self {
        PoseBlocks { position: imu.position, orientation: imu.orientation }
    }

    /// A clone of a FIFO whose sources are `[position, orientation]` in this order
    /// (a wrong layout fails with `TypeMismatch` when the model reads the state).
    pub fn of_clone(entry: &CloneEntry) -> Result<Self> {
        if entry.blocks.len() < 2 {
            return Err(FilterError::model(
                "pose clone",
                format!("clone {} has {} blocks, expected [position, orientation]", entry.seq, entry.blocks.len()),
            ));
        }
        Ok(PoseBlocks { position: entry.block(0), orientation: entry.block(1) })
    }

    /// `(p_WI, R_WI)` as a vector and a rotation matrix.
    pub fn read(&self, state: &State) -> Result<(Vector3<f64>, Matrix3<f64>)> {
        let p = *state.get(self.position)?;
        let r = state.get(self.orientation)?.to_rotation_matrix().into_inner();
        Ok((p, r))
    }
}

/// Standard deviations of a radar detection in the sensor's spherical coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphericalSigmas {
    /// m.
    pub range: f64,
    /// rad, about the radar z axis.
    pub azimuth: f64,
    /// rad, above the radar x-y plane.
    pub elevation: f64,
}

/// The covariance of a detected point (radar frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PointNoise {
    /// `σ² I`, m.
    Isotropic { sigma: f64 },
    /// Independent range, azimuth and elevation errors mapped to Cartesian
    /// coordinates at the point ([`spherical_point_covariance`]).
    Spherical(SphericalSigmas),
}

impl PointNoise {
    /// The 3x3 covariance of the detection at `point` (radar frame).
    pub fn covariance(&self, point: &Vector3<f64>) -> Result<Matrix3<f64>> {
        match self {
            PointNoise::Isotropic { sigma } if sigma.is_finite() => Ok(Matrix3::identity() * (sigma * sigma)),
            PointNoise::Isotropic { sigma } => {
                Err(FilterError::model("point noise", format!("isotropic sigma {sigma} is not finite")))
            }
            PointNoise::Spherical(s) => spherical_point_covariance(point, s),
        }
    }

    /// The same noise with its angular sigmas times `factor` (the range σ kept; an
    /// isotropic σ, which has no angular part of its own, is scaled whole).
    pub fn with_angles_scaled(&self, factor: f64) -> PointNoise {
        match *self {
            PointNoise::Isotropic { sigma } => PointNoise::Isotropic { sigma: sigma * factor },
            PointNoise::Spherical(s) => PointNoise::Spherical(SphericalSigmas {
                azimuth: s.azimuth * factor,
                elevation: s.elevation * factor,
                ..s
            }),
        }
    }
}

/// Covariance of a point `r = ρ [cos e cos a, cos e sin a, sin e]` (radar frame,
/// azimuth `a = atan2(y, x)`, elevation `e = atan2(z, √(x²+y²))`) whose range,
/// azimuth and elevation have independent errors: `Σ = J diag(σ_ρ², σ_a², σ_e²) Jᵀ`
/// with the columns of `J = ∂r/∂(ρ, a, e)`:
///
/// ```text
/// ∂r/∂ρ = r/ρ,   ∂r/∂a = ρ cos e [−sin a, cos a, 0],   ∂r/∂e = ρ [−sin e cos a, −sin e sin a, cos e]
/// ```
///
/// First order: exact as the angular sigmas go to zero. Fails for points closer than
/// [`MIN_RANGE`] or non-finite input.
pub fn spherical_point_covariance(point: &Vector3<f64>, sigmas: &SphericalSigmas) -> Result<Matrix3<f64>> {
    let (_, u) = range_and_direction(point, "point noise", "detection")?;
    if !(sigmas.range.is_finite() && sigmas.azimuth.is_finite() && sigmas.elevation.is_finite()) {
        return Err(FilterError::model("point noise", format!("non-finite spherical sigmas {sigmas:?}")));
    }
    // ∂p/∂azimuth = ρ cos(el) (−sin az, cos az, 0) and ∂p/∂elevation =
    // ρ (−sin el cos az, −sin el sin az, cos el), written with the point's coordinates
    // (no trigonometry: ρ cos el = |p_xy|, ρ sin el = z). On the z axis the azimuth is 0.
    let rxy = point.xy().norm();
    let (ca, sa) = if rxy > 0.0 { (point.x / rxy, point.y / rxy) } else { (1.0, 0.0) };
    let d_azimuth = Vector3::new(-sa * rxy, ca * rxy, 0.0);
    let d_elevation = Vector3::new(-point.z * ca, -point.z * sa, rxy);
    let j = Matrix3::from_columns(&[u, d_azimuth, d_elevation]);
    let variances = Vector3::new(sigmas.range.powi(2), sigmas.azimuth.powi(2), sigmas.elevation.powi(2));
    Ok(j * Matrix3::from_diagonal(&variances) * j.transpose())
}

/// `(|v|, v/|v|)`, or a model error naming `what` when `v` is shorter than
/// [`MIN_RANGE`] or not finite (its direction, and every range Jacobian, would be NaN).
pub fn range_and_direction(v: &Vector3<f64>, model: &str, what: &str) -> Result<(f64, Vector3<f64>)> {
    let range = v.norm();
    if !range.is_finite() {
        return Err(FilterError::model(model, format!("{what} {v:?} is not finite")));
    }
    if range < MIN_RANGE {
        return Err(FilterError::model(
            model,
            format!("{what} at range {range:.3e} m is closer than {MIN_RANGE} m: no direction"),
        ));
    }
    Ok((range, v / range))
}

/// Checks a standard deviation given to a model's constructor.
pub(crate) fn check_sigma(model: &str, what: &str, sigma: f64) -> Result<()> {
    if sigma.is_finite() && sigma > 0.0 {
        Ok(())
    } else {
        Err(FilterError::model(model, format!("{what} {sigma} must be positive and finite")))
    }
}
