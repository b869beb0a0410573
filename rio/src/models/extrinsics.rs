//! The radar extrinsics `T_IR` (`p_I = R_IR p_R + t_IR`) as two filter blocks,
//! estimated online (the paper's state `x_R`, eq. 1) or held fixed.

use eskf::{AnyBlockId, BlockId, Filter, Result, So3, State};
use nalgebra::{Matrix3, Vector3};
use sensors::Extrinsics;

/// Handles of the calibration blocks. Every radar model reads both and lists their
/// Jacobians; when they are fixed parameters the framework ignores those Jacobians.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RadarExtrinsics {
    /// `t_IR`: the radar origin in the IMU frame, m.
    pub translation: BlockId<Vector3<f64>>,
    /// `R_IR`: rotates radar-frame vectors into the IMU frame.
    pub rotation: BlockId<So3>,
}

/// Whether the extrinsics are estimated, and their prior if so.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Calibration {
    /// Fixed parameters (calibration off): no error state, no covariance.
    Fixed,
    /// Estimated blocks with independent priors: per axis, m and rad (right perturbation).
    Estimated { translation_sigma: f64, rotation_sigma: f64 },
}

impl RadarExtrinsics {
    /// Adds `t_IR` and `R_IR` to `filter` with the value `initial`, estimated or fixed.
    pub fn add_to(filter: &mut Filter, initial: &Extrinsics, calibration: Calibration) -> Result<Self> {
        match calibration {
            Calibration::Fixed => Ok(RadarExtrinsics {
                translation: filter.add_parameter("t_IR", initial.translation)?,
                rotation: filter.add_parameter("R_IR", initial.rotation)?,
            }),
            Calibration::Estimated { translation_sigma, rotation_sigma } => Ok(RadarExtrinsics {
                translation: filter.add_block("t_IR", initial.translation, &[translation_sigma; 3])?,
                rotation: filter.add_block("R_IR", initial.rotation, &[rotation_sigma; 3])?,
            }),
        }
    }

    /// Both blocks, translation first.
    pub fn all(&self) -> [AnyBlockId; 2] {
        [self.translation.any(), self.rotation.any()]
    }

    /// The current value of the extrinsics.
    pub fn read(&self, state: &State) -> Result<Extrinsics> {
        Ok(Extrinsics { translation: *state.get(self.translation)?, rotation: *state.get(self.rotation)? })
    }

    /// `(t_IR, R_IR)` as a vector and a rotation matrix, for the models.
    pub(crate) fn read_matrices(&self, state: &State) -> Result<(Vector3<f64>, Matrix3<f64>)> {
        let t = *state.get(self.translation)?;
        let r = state.get(self.rotation)?.to_rotation_matrix().into_inner();
        Ok((t, r))
    }
}
