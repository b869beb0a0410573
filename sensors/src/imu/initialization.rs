//! Initial IMU state and covariance: from a stretch at rest, or from a given state.

use super::noise::ImuNoise;
use super::rest::{InitError, RestDetector, RestPeriod};
use super::state::{ImuState, IDX_BA, IDX_BG, IDX_P, IDX_THETA, IDX_V};
use super::strapdown::GRAVITY_MAGNITUDE;
use super::transition::ImuMatrix;
use crate::data::ImuSample;
use eskf::so3;
use eskf::Time;
use nalgebra::{Matrix3, SMatrix, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

/// An initial state and its 15x15 error covariance (order [p, theta, v, b_a, b_g]).
#[derive(Clone, Copy, Debug)]
pub struct ImuInit {
    /// The time the state refers to.
    pub t: Time,
    pub state: ImuState,
    pub covariance: ImuMatrix,
}

/// Priors and floors of the initialisation at rest.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RestInitConfig {
    pub detector: RestDetector,
    /// Prior sigma of every orientation axis, rad; what yaw keeps (rest says nothing of it).
    pub yaw_sigma: f64,
    /// Prior sigma of the accelerometer bias, m/s^2. At rest only its component
    /// along gravity is observed; the horizontal part keeps this sigma and is
    /// fully correlated with the roll/pitch error.
    pub accel_bias_sigma: f64,
    /// Position sigma, m: the origin is defined here, so small.
    pub position_sigma: f64,
    /// Velocity sigma, m/s.
    pub velocity_sigma: f64,
    /// Floor on the sigma of the mean specific force, m/s^2 (noise-free data would
    /// otherwise claim perfect tilt knowledge).
    pub min_accel_mean_sigma: f64,
    /// Floor on the gyro-bias sigma, rad/s.
    pub min_gyro_bias_sigma: f64,
}

impl Default for RestInitConfig {
    fn default() -> Self {
        RestInitConfig {
            detector: RestDetector::default(),
            yaw_sigma: 1.0,
            accel_bias_sigma: 0.1,
            position_sigma: 1e-3,
            velocity_sigma: 1e-2,
            min_accel_mean_sigma: 1e-3,
            min_gyro_bias_sigma: 1e-5,
        }
    }
}

/// Detects the first rest period and initialises from it, at its last sample:
/// - roll, pitch from the mean specific force f (at rest f = R^T [0, 0, g]):
///   roll = atan2(f_y, f_z), pitch = atan2(-f_x, sqrt(f_y^2 + f_z^2)), yaw = 0;
/// - b_g = mean rate; b_a = f - R^T [0, 0, g], i.e. the excess of |f| over g along f;
/// - p = 0, v = 0.
///
/// Covariance: orientation and accelerometer bias come from one linearised
/// observation, mean `f = R^T [0,0,g] + b_a + n` with `R = R_hat Exp(dtheta)`:
/// `y = [u]x dtheta + db_a + n`, `u = R_hat^T [0,0,g]`, `Cov(n)` = sample covariance / N
/// (floored). Fused with the priors (yaw_sigma on dtheta, accel_bias_sigma on b_a)
/// in information form, it yields tight roll/pitch correlated with the horizontal
/// bias, loose yaw, and a tight vertical bias. Gyro bias: per-axis sample
/// variance / N (floored). Position and velocity: the configured sigmas.
pub fn init_from_rest(
    samples: &[ImuSample],
    noise: &ImuNoise,
    config: &RestInitConfig,
) -> Result<(ImuInit, RestPeriod), InitError> {
    let period = config.detector.detect(samples, noise)?;
    let rest = &samples[period.first..=period.last];
    let n = rest.len() as f64;
    let mean_f = rest.iter().map(|s| s.accel).sum::<Vector3<f64>>() / n;
    let mean_w = rest.iter().map(|s| s.gyro).sum::<Vector3<f64>>() / n;
    let mut cov_f = Matrix3::zeros();
    let mut var_w = Vector3::zeros();
    for s in rest {
        let df = s.accel - mean_f;
        cov_f += df * df.transpose();
        var_w += (s.gyro - mean_w).component_mul(&(s.gyro - mean_w));
    }
    let dof = (n - 1.0).max(1.0);
    cov_f /= dof;
    var_w /= dof;

    let roll = mean_f.y.atan2(mean_f.z);
    let pitch = (-mean_f.x).atan2((mean_f.y * mean_f.y + mean_f.z * mean_f.z).sqrt());
    let q = UnitQuaternion::from_euler_angles(roll, pitch, 0.0);
    let u = q.inverse_transform_vector(&Vector3::new(0.0, 0.0, GRAVITY_MAGNITUDE));
    let b_a = mean_f - u;

    // Information form over [dtheta, db_a].
    let cov_mean = cov_f / n + Matrix3::identity() * config.min_accel_mean_sigma.powi(2);
    let info_n = cov_mean.try_inverse().ok_or(InitError::Degenerate)?;
    let mut h = SMatrix::<f64, 3, 6>::zeros();
    h.fixed_view_mut::<3, 3>(0, 0).copy_from(&so3::hat(&u));
    h.fixed_view_mut::<3, 3>(0, 3).copy_from(&Matrix3::identity());
    let mut info = h.transpose() * info_n * h;
    for k in 0..3 {
        info[(k, k)] += config.yaw_sigma.powi(-2);
        info[(3 + k, 3 + k)] += config.accel_bias_sigma.powi(-2);
    }
    let post = info.cholesky().ok_or(InitError::Degenerate)?.inverse();

    let mut cov = ImuMatrix::zeros();
    cov.fixed_view_mut::<3, 3>(IDX_THETA, IDX_THETA).copy_from(&post.fixed_view::<3, 3>(0, 0));
    cov.fixed_view_mut::<3, 3>(IDX_THETA, IDX_BA).copy_from(&post.fixed_view::<3, 3>(0, 3));
    cov.fixed_view_mut::<3, 3>(IDX_BA, IDX_THETA).copy_from(&post.fixed_view::<3, 3>(3, 0));
    cov.fixed_view_mut::<3, 3>(IDX_BA, IDX_BA).copy_from(&post.fixed_view::<3, 3>(3, 3));
    for k in 0..3 {
        cov[(IDX_P + k, IDX_P + k)] = config.position_sigma.powi(2);
        cov[(IDX_V + k, IDX_V + k)] = config.velocity_sigma.powi(2);
        cov[(IDX_BG + k, IDX_BG + k)] = (var_w[k] / n).max(config.min_gyro_bias_sigma.powi(2));
    }
    let state = ImuState { p: Vector3::zeros(), q, v: Vector3::zeros(), b_a, b_g: mean_w };
    Ok((ImuInit { t: period.end, state, covariance: cov }, period))
}

/// Per-axis standard deviations of an initial state given from outside
/// (e.g. the first ground-truth pose). Orientation sigmas are of the body-frame
/// perturbation dtheta.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct InitSigmas {
    /// m.
    pub position: Vector3<f64>,
    /// rad, body frame.
    pub orientation: Vector3<f64>,
    /// m/s.
    pub velocity: Vector3<f64>,
    /// m/s^2.
    pub accel_bias: Vector3<f64>,
    /// rad/s.
    pub gyro_bias: Vector3<f64>,
}

impl Default for InitSigmas {
    /// Ground-truth-quality pose and velocity, consumer-grade bias priors.
    fn default() -> Self {
        InitSigmas {
            position: Vector3::repeat(1e-2),
            orientation: Vector3::repeat(1e-2),
            velocity: Vector3::repeat(5e-2),
            accel_bias: Vector3::repeat(0.1),
            gyro_bias: Vector3::repeat(5e-3),
        }
    }
}

/// Initialises from a given state with independent per-axis sigmas (diagonal covariance).
pub fn init_from_state(t: Time, state: ImuState, sigmas: &InitSigmas) -> ImuInit {
    let mut cov = ImuMatrix::zeros();
    let blocks = [
        (IDX_P, sigmas.position),
        (IDX_THETA, sigmas.orientation),
        (IDX_V, sigmas.velocity),
        (IDX_BA, sigmas.accel_bias),
        (IDX_BG, sigmas.gyro_bias),
    ];
    for (off, s) in blocks {
        for k in 0..3 {
            cov[(off + k, off + k)] = s[k] * s[k];
        }
    }
    ImuInit { t, state, covariance: cov }
}
