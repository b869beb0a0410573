//! The zero-angular-rate measurement at rest: still on the ground, the gyroscope reads its
//! bias, so the mean of a scan's IMU window measures it, `ω̄ = b_g + n`, with `n` the
//! window mean's noise, `n ~ N(0, diag(σ̄²))`, `σ̄` from the window's own scatter (the
//! gyro's noise as the data shows it, vibration included; floored at `MIN_SIGMA`). Three
//! rows gated as one group; `H_bg = I`, the residual is `ω̄ − b_g`. It refines the bias
//! that the start took from the first seconds of rest and keeps the yaw still while the
//! vehicle rests (docs/rio.md, "Zero velocity").

use crate::models::DEFAULT_GATE_PROBABILITY;
use eskf::{BlockId, FilterError, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix3, Vector3};

/// Smallest σ of a window mean, rad/s: a noise-free gyro's exact reading still has a
/// variance to divide by.
pub const MIN_SIGMA: f64 = 1e-7;

#[derive(Clone, Debug, PartialEq)]
pub struct ZeroAngularRate {
    pub gyro_bias: BlockId<Vector3<f64>>,
    /// `ω̄`: the window's mean gyroscope reading, rad/s (IMU frame).
    pub mean: Vector3<f64>,
    /// σ of that mean per axis, rad/s (at least `MIN_SIGMA`).
    pub sigma: Vector3<f64>,
    probability: f64,
}

crate::models::gated_model!(ZeroAngularRate);

impl ZeroAngularRate {
    /// Fails if `mean` or `sigma` is not finite or a σ is negative.
    pub fn new(gyro_bias: BlockId<Vector3<f64>>, mean: Vector3<f64>, sigma: Vector3<f64>) -> Result<Self> {
        let finite = mean.iter().chain(sigma.iter()).all(|x| x.is_finite());
        if !finite || sigma.iter().any(|s| *s < 0.0) {
            return Err(FilterError::model(
                "zero angular rate",
                format!("window mean {mean:?} or its sigma {sigma:?} is not finite and non-negative"),
            ));
        }
        Ok(ZeroAngularRate {
            gyro_bias,
            mean,
            sigma: sigma.map(|s| s.max(MIN_SIGMA)),
            probability: DEFAULT_GATE_PROBABILITY,
        })
    }
}

impl MeasurementModel for ZeroAngularRate {
    fn name(&self) -> &str {
        "zero angular rate"
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let b_g = state.get(self.gyro_bias)?;
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&(self.mean - b_g));
        lin.set_jacobian(self.gyro_bias, 0, &Matrix3::identity());
        for k in 0..3 {
            lin.set_variance(k, self.sigma[k] * self.sigma[k]);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}
