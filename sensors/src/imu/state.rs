//! The nominal IMU state and its error-state retraction.

use eskf::so3;
use nalgebra::{SVector, UnitQuaternion, Vector3};

/// Dimension of the IMU error state.
pub const IMU_DOF: usize = 15;
/// Offsets of the error-state blocks, each 3 wide, in the project-wide order
/// [dp, dtheta, dv, db_a, db_g].
pub const IDX_P: usize = 0;
pub const IDX_THETA: usize = 3;
pub const IDX_V: usize = 6;
pub const IDX_BA: usize = 9;
pub const IDX_BG: usize = 12;

/// A 15-dimensional IMU error-state vector, ordered as the offsets above.
pub type ImuError = SVector<f64, IMU_DOF>;

/// Nominal IMU state: pose and velocity of the IMU frame in the world, and the
/// sensor biases (subtracted from the measurements: f = f_meas - b_a).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuState {
    /// World-frame position of the IMU origin, m.
    pub p: Vector3<f64>,
    /// R_WI, Hamilton: rotates IMU-frame vectors into the world.
    pub q: UnitQuaternion<f64>,
    /// World-frame velocity of the IMU origin, m/s.
    pub v: Vector3<f64>,
    /// Accelerometer bias, IMU frame, m/s^2.
    pub b_a: Vector3<f64>,
    /// Gyroscope bias, IMU frame, rad/s.
    pub b_g: Vector3<f64>,
}

impl Default for ImuState {
    fn default() -> Self {
        ImuState {
            p: Vector3::zeros(),
            q: UnitQuaternion::identity(),
            v: Vector3::zeros(),
            b_a: Vector3::zeros(),
            b_g: Vector3::zeros(),
        }
    }
}

impl ImuState {
    /// x ⊞ e: p + dp, q * Exp(dtheta) (body-frame perturbation), v + dv, biases additive.
    pub fn boxplus(&self, e: &ImuError) -> ImuState {
        let blk = |i: usize| Vector3::new(e[i], e[i + 1], e[i + 2]);
        ImuState {
            p: self.p + blk(IDX_P),
            q: self.q * so3::exp(&blk(IDX_THETA)),
            v: self.v + blk(IDX_V),
            b_a: self.b_a + blk(IDX_BA),
            b_g: self.b_g + blk(IDX_BG),
        }
    }

    /// self ⊟ other: the error e with other ⊞ e = self.
    pub fn boxminus(&self, other: &ImuState) -> ImuError {
        let mut e = ImuError::zeros();
        e.fixed_rows_mut::<3>(IDX_P).copy_from(&(self.p - other.p));
        e.fixed_rows_mut::<3>(IDX_THETA).copy_from(&so3::log(&(other.q.inverse() * self.q)));
        e.fixed_rows_mut::<3>(IDX_V).copy_from(&(self.v - other.v));
        e.fixed_rows_mut::<3>(IDX_BA).copy_from(&(self.b_a - other.b_a));
        e.fixed_rows_mut::<3>(IDX_BG).copy_from(&(self.b_g - other.b_g));
        e
    }
}
