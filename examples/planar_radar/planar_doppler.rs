//! The measurement model of a planar (range-azimuth) radar: the Doppler of a static
//! point whose elevation the radar does not measure (docs/plugin-radar.md, "4. The
//! measurement model"). Every point comes with z = 0 in the radar frame; its true
//! direction is
//!
//! ```text
//! n = cos e · u + sin e · e_z,   u = [cos a, sin a, 0],   |e| ≤ E (the vertical beam)
//! ```
//!
//! so its Doppler is `d = −nᵀ v_R = −cos e · uᵀ v_R − sin e · v_z` (docs/conventions.md:
//! positive when the range grows). The model predicts with the in-plane direction and
//! carries the unknown elevation as noise:
//!
//! ```text
//! h   = −uᵀ v_R,      v_R = R_IRᵀ (R_WIᵀ v_W + (ω̃ − b_g) × t_IR)      (Michalczyk et al. 2023, eq. 7)
//! d − h = (1 − cos e) uᵀ v_R − sin e · v_z                           (the elevation error)
//! R   = σ² + m₂ (uᵀ v_R)² + s₂ v_z²,    m₂ = E[(1 − cos e)²],   s₂ = E[sin² e]
//! ```
//!
//! `R` is the mean square of the elevation error (the cross term `E[(1 − cos e) sin e]`
//! vanishes for a symmetric beam), so the small bias `E[1 − cos e] uᵀ v_R` is counted
//! as noise too. With `e` uniform on `[−E, E]` ([`elevation_moments`]):
//!
//! ```text
//! s₂ = 1/2 − sin 2E / 4E ≈ E²/3,    m₂ = 3/2 − 2 sin E / E + sin 2E / 4E ≈ E⁴/20
//! ```
//!
//! `R` is evaluated at the current estimate of `v_R` and not differentiated (the usual
//! EKF treatment of state-dependent noise). Jacobians (`a = −uᵀ R_IRᵀ`, right
//! perturbations; the identities of docs/rio-models.md, "Notation and conventions"):
//!
//! ```text
//! H_v = a R_WIᵀ     H_θ = a [R_WIᵀ v_W]×     H_bg = a [t_IR]×     H_t = a [ω̃ − b_g]×     H_RIR = −uᵀ [v_R]×
//! ```
//!
//! The pose and extrinsics blocks come from rio's shared radar geometry
//! (`rio::models::RadarGeometry`, rio/src/models/radar_geometry.rs), the velocity and
//! gyro-bias blocks from the IMU's.

use eskf::so3::hat;
use eskf::{BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix1x3, Vector3};
use rio::estimator::EstimatorBlocks;
use rio::models::{RadarGeometry, DEFAULT_GATE_PROBABILITY, MIN_RANGE};
use sensors::RadarPoint;

const NAME: &str = "planar doppler";

/// `(m₂, s₂) = (E[(1 − cos e)²], E[sin² e])` for an elevation uniform on `[−E, E]`.
pub fn elevation_moments(max_elevation: f64) -> (f64, f64) {
    let e = max_elevation;
    if e < 0.05 {
        // The series: the closed forms cancel badly for a thin beam.
        return (e.powi(4) / 20.0 - e.powi(6) / 168.0, e * e / 3.0 - e.powi(4) / 15.0);
    }
    let (sinc, sinc2) = (e.sin() / e, (2.0 * e).sin() / (4.0 * e));
    (1.5 - 2.0 * sinc + sinc2, 0.5 - sinc2)
}

/// `u = [cos a, sin a, 0]` of a detection (radar frame; any z is ignored), or None when
/// it has no azimuth (closer than [`MIN_RANGE`] in the plane) or is not finite.
pub fn in_plane_direction(point: &RadarPoint) -> Option<Vector3<f64>> {
    let in_plane = point.position.xy().norm();
    (in_plane >= MIN_RANGE && in_plane.is_finite() && point.doppler.is_finite())
        .then(|| Vector3::new(point.position.x / in_plane, point.position.y / in_plane, 0.0))
}

/// One detection: its in-plane direction and its Doppler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanarPoint {
    /// `u = [cos a, sin a, 0]`, radar frame.
    pub direction: Vector3<f64>,
    /// m/s, positive when the range grows.
    pub doppler: f64,
}

/// Dopplers of the static points of one planar scan, one row per point, each gated alone.
#[derive(Clone, Debug, PartialEq)]
pub struct PlanarDoppler {
    /// The current pose and the extrinsics: `R_WI`, `t_IR`, `R_IR` (the position is not read).
    pub geometry: RadarGeometry,
    pub velocity: BlockId<Vector3<f64>>,
    pub gyro_bias: BlockId<Vector3<f64>>,
    /// `ω̃`: the gyroscope reading at the scan time (IMU frame), rad/s.
    pub gyro: Vector3<f64>,
    /// Doppler noise σ of the radar itself, m/s.
    pub sigma: f64,
    /// `(m₂, s₂)` of the vertical beam.
    pub moments: (f64, f64),
    /// Chi-squared probability of the per-point gate.
    pub probability: f64,
    pub points: Vec<PlanarPoint>,
}

impl PlanarDoppler {
    /// A model over `points` (radar frame; any z is ignored: only the azimuth is used)
    /// for a radar whose beam reaches `max_elevation` rad above and below its plane, on the
    /// estimator's blocks. Fails for a point without azimuth ([`in_plane_direction`]).
    pub fn new<'a>(
        blocks: &EstimatorBlocks,
        gyro: Vector3<f64>,
        points: impl IntoIterator<Item = &'a RadarPoint>,
        sigma: f64,
        max_elevation: f64,
    ) -> Result<Self> {
        if !(sigma > 0.0 && sigma.is_finite() && (0.0..=std::f64::consts::FRAC_PI_2).contains(&max_elevation)) {
            return Err(FilterError::model(NAME, format!("sigma {sigma} or max elevation {max_elevation} invalid")));
        }
        if !gyro.iter().all(|w| w.is_finite()) {
            return Err(FilterError::model(NAME, format!("gyroscope reading {gyro:?} is not finite")));
        }
        let points = points
            .into_iter()
            .map(|p| match in_plane_direction(p) {
                Some(direction) => Ok(PlanarPoint { direction, doppler: p.doppler }),
                None => Err(FilterError::model(NAME, format!("point {:?} has no azimuth", p.position))),
            })
            .collect::<Result<_>>()?;
        Ok(PlanarDoppler {
            geometry: blocks.radar_geometry(),
            velocity: blocks.imu.velocity,
            gyro_bias: blocks.imu.gyro_bias,
            gyro,
            sigma,
            moments: elevation_moments(max_elevation),
            probability: DEFAULT_GATE_PROBABILITY,
            points,
        })
    }
}

impl MeasurementModel for PlanarDoppler {
    fn name(&self) -> &str {
        NAME
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let (_, r_wi) = self.geometry.pose.read(state)?;
        let extrinsics = self.geometry.extrinsics.read(state)?;
        let (t_ir, r_ir) = (extrinsics.translation, extrinsics.rotation.to_rotation_matrix().into_inner());
        let v_w = *state.get(self.velocity)?;
        let omega = self.gyro - state.get(self.gyro_bias)?;
        let v_body = r_wi.transpose() * v_w;
        let v_radar = r_ir.transpose() * (v_body + omega.cross(&t_ir));
        let (hat_v_body, hat_t, hat_omega, hat_v_radar) = (hat(&v_body), hat(&t_ir), hat(&omega), hat(&v_radar));
        let (m2, s2) = self.moments;
        let (orientation, ext) = (self.geometry.pose.orientation, self.geometry.extrinsics);

        let mut lin = Linearization::with_groups_of(self.points.len(), 1);
        for (i, point) in self.points.iter().enumerate() {
            let u = point.direction;
            let a: Matrix1x3<f64> = -(r_ir * u).transpose();
            let in_plane = u.dot(&v_radar);
            lin.residual[i] = point.doppler + in_plane;
            lin.set_jacobian(self.velocity, i, &(a * r_wi.transpose()));
            lin.set_jacobian(orientation, i, &(a * hat_v_body));
            lin.set_jacobian(self.gyro_bias, i, &(a * hat_t));
            lin.set_jacobian(ext.translation, i, &(a * hat_omega));
            lin.set_jacobian(ext.rotation, i, &(-u.transpose() * hat_v_radar));
            // The unknown elevation: its error grows with the speed along u and across the plane.
            lin.set_variance(i, self.sigma * self.sigma + m2 * in_plane * in_plane + s2 * v_radar.z * v_radar.z);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}
