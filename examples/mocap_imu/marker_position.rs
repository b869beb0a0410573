//! The measurement model of the example filter: a motion-capture system sees one
//! marker fixed on the body at lever arm `l` (IMU frame):
//!
//! ```text
//! z = p + R l + n,   n ~ N(0, σ² I)
//! H_p = I,   H_θ = −R [l]×        (from R ⊞ δθ = R Exp(δθ): R Exp(δθ) l ≈ R l − R [l]× δθ)
//! ```

use eskf::{BlockId, Gating, Linearization, MeasurementModel, Result, So3, State};
use nalgebra::{Matrix3, Vector3};

pub struct MarkerPosition {
    pub position: BlockId<Vector3<f64>>,
    pub orientation: BlockId<So3>,
    /// Marker position in the IMU frame, m.
    pub lever_arm: Vector3<f64>,
    /// Measured marker position in the world, m.
    pub measured: Vector3<f64>,
    /// Standard deviation per axis, m.
    pub sigma: f64,
}

impl MeasurementModel for MarkerPosition {
    fn name(&self) -> &str {
        "marker position"
    }

    fn linearize(&self, state: &State) -> Result<Linearization> {
        let p = state.get(self.position)?;
        let r = state.get(self.orientation)?.to_rotation_matrix().into_inner();
        let mut lin = Linearization::new(3);
        lin.residual.copy_from(&(self.measured - (p + r * self.lever_arm)));
        lin.set_jacobian(self.position, 0, &Matrix3::identity());
        lin.set_jacobian(self.orientation, 0, &(-r * eskf::so3::hat(&self.lever_arm)));
        for i in 0..3 {
            lin.set_variance(i, self.sigma * self.sigma);
        }
        Ok(lin)
    }

    fn gating(&self) -> Gating {
        Gating::Whole { probability: 0.999 }
    }
}
