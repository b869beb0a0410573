//! The zero-velocity measurement: the IMU's world velocity is zero, `z = 0 = v_W + n`,
//! `n ~ N(0, σ² I)`, three rows gated as one group. `H_v = I`: the residual is `−v_W`.

use crate::models::DEFAULT_GATE_PROBABILITY;
use eskf::{BlockId, Gating, Linearization, MeasurementModel, Result, State};
use nalgebra::{Matrix3, Vector3};

#[derive(Clone, Debug, PartialEq)]
pub struct ZeroVelocity {
    /// `v_W`: the IMU's velocity block.
    pub velocity: BlockId<Vector3<f64>>,
    /// σ per axis, m/s.
    pub sigma: f64,
    probability: f64,
}

crate::models::gated_model!(ZeroVelocity);

impl ZeroVelocity {
    /// Fails if `sigma` is not positive and finite.
    pub fn new(velocity: BlockId<Vector3<f64>>, sigma: f64) -> Result<Self> {
        crate::models::check_sigma("zero velocity", "sigma", sigma)?;
        Ok(ZeroVelocity { velocity, sigma, probability: DEFAULT_GATE_PROBABILITY })
    }
}

impl MeasurementModel for ZeroVelocity {
    fn name(&self) -> &str {
        "zero velocity"
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let v = state.get(self.velocity)?;
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&-v);
        lin.set_jacobian(self.velocity, 0, &Matrix3::identity());
        for k in 0..3 {
            lin.set_variance(k, self.sigma * self.sigma);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::PerGroup { probability: self.probability }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_model_is_gated_in_its_construction_and_a_bad_probability_is_an_error() {
        let mut filter = eskf::Filter::new();
        let v = filter.add_block("velocity", Vector3::zeros(), &[1.0; 3]).unwrap();
        let model = ZeroVelocity::new(v, 0.025).unwrap();
        assert_eq!(model.gate_probability(), DEFAULT_GATE_PROBABILITY);
        assert_eq!(model.clone().gated(0.95).unwrap().gate_probability(), 0.95);
        let e = model.gated(99.0).unwrap_err();
        assert!(e.to_string().contains("99"), "{e}");
    }
}
