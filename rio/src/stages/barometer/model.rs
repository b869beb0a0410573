//! The barometer's height measurement (docs/rio-models.md, "Barometer"):
//!
//! `h = p_z − τ v_z + b + n`, `n ~ N(0, σ²)`,
//!
//! with `h` the height the standard atmosphere gives for the measured pressure
//! (sensors::baro), averaged over a window whose mean time is `τ` before the state's
//! (window.rs), `p_z` and `v_z` the IMU's world height and vertical velocity (z up,
//! docs/conventions.md) and `b` the barometer's offset: the unknown reference pressure
//! and its slow drift, as a height. `H_p = [0 0 1]`, `H_v = [0 0 −τ]`, `H_b = 1`; the
//! residual is `h − (p_z − τ v_z + b)`.

use eskf::{BlockId, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix1, RowVector3, Vector3};

#[derive(Clone, Debug, PartialEq)]
pub struct BaroHeight {
    /// `p_WI`: the IMU's position block.
    pub position: BlockId<Vector3<f64>>,
    /// `v_W`: the IMU's velocity block.
    pub velocity: BlockId<Vector3<f64>>,
    /// `b`: the offset block, m.
    pub offset: BlockId<f64>,
    /// `h`: the barometer's (mean) height, m.
    pub height: f64,
    /// `τ`: how long before the state's time `h` applies, s.
    pub lag_s: f64,
    /// σ of `n`, m (the stage inflates it for outliers).
    pub sigma: f64,
}

impl BaroHeight {
    /// The predicted height `p_z − τ v_z + b`.
    pub fn predict(&self, state: &State) -> Result<f64> {
        let v_z = state.get(self.velocity)?.z;
        Ok(state.get(self.position)?.z - self.lag_s * v_z + *state.get(self.offset)?)
    }
}

impl MeasurementModel for BaroHeight {
    fn name(&self) -> &str {
        "barometer height"
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        crate::models::check_sigma("barometer height", "sigma", self.sigma)?;
        let mut lin = Linearization::new(1);
        lin.residual[0] = self.height - self.predict(state)?;
        lin.set_jacobian(self.position, 0, &RowVector3::new(0.0, 0.0, 1.0));
        lin.set_jacobian(self.velocity, 0, &RowVector3::new(0.0, 0.0, -self.lag_s));
        lin.set_jacobian(self.offset, 0, &Matrix1::identity());
        lin.set_variance(0, self.sigma * self.sigma);
        Ok(lin)
    }

    /// The stage gates (it reports what it rejected, and re-anchors the offset).
    fn gating(&self) -> Gating {
        Gating::Off
    }
}
