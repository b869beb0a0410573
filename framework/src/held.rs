//! Held directions: error directions of one block that the updates leave alone for a while
//! (docs/framework.md, "Held directions").
//!
//! The observability-constrained update (crate::unobservable) removes, for good, the
//! directions no measurement can ever inform (a gauge). Some directions are uninformed only
//! for a while: the rotation of a sensor's calibration about an axis the motion does not
//! excite yet. A linearisation at an estimate that is itself noisy still claims a little
//! information along them, scan after scan, and the correlated error of that estimate turns
//! the block. Held, every update's Jacobian on the block is projected onto the complement of
//! the directions `D` (`H_b ← H_b (I − D (DᵀD)⁻¹ Dᵀ)`), so the updates gain no information
//! along them; what the block's other directions and the other blocks learn is unchanged.

use crate::error::{FilterError, Result};
use crate::filter::Filter;
use crate::model::BlockJacobian;
use crate::state::AnyBlockId;
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};
use nalgebra::DMatrix;

/// One held block: its id, how many directions are held, and the projector
/// `I − D (DᵀD)⁻¹ Dᵀ` (DOF × DOF).
#[derive(Clone, Debug)]
pub(crate) struct HeldBlock {
    pub(crate) block: AnyBlockId,
    pub(crate) directions: usize,
    pub(crate) projector: DMatrix<f64>,
}

impl Filter {
    /// Holds the `directions` (DOF × k, columns in the block's error coordinates, full column
    /// rank) of an estimated block for the updates that follow, until
    /// [`release_held_directions`](Self::release_held_directions). Holding a block again
    /// replaces its directions; `k = DOF` holds the whole block.
    pub fn hold_directions(&mut self, id: impl Into<AnyBlockId>, directions: &DMatrix<f64>) -> Result<()> {
        let id = id.into();
        let name = self.state().name(id)?.to_string();
        if directions.ncols() == 0 {
            return Err(FilterError::dim(format!("held directions of '{name}'"), "at least one direction", 0));
        }
        let range = self.checked_rows_range(id, directions, directions.ncols(), "held directions")?;
        let gram = directions.transpose() * directions;
        let Some(inverse) = gram.try_inverse() else {
            return Err(FilterError::model("hold directions", format!("the directions of '{name}' are dependent")));
        };
        let projector = DMatrix::identity(range.len(), range.len()) - directions * inverse * directions.transpose();
        self.held.retain(|h| h.block != id);
        self.held.push(HeldBlock { block: id, directions: directions.ncols(), projector });
        Ok(())
    }

    /// Releases every held direction: the updates inform every direction again.
    pub fn release_held_directions(&mut self) {
        self.held.clear();
    }

    /// The blocks whose directions are held, with the number of directions each.
    pub fn held_directions(&self) -> Vec<(AnyBlockId, usize)> {
        self.held.iter().map(|h| (h.block, h.directions)).collect()
    }

    /// Projects the held blocks' columns of the compact Jacobian `h`, whose column `c`
    /// is DOF `hcols[c].1` of the block of `jacobians[hcols[c].0]`.
    pub(crate) fn project_held(&self, jacobians: &[BlockJacobian], hcols: &[(usize, usize)], h: &mut Mat<f64>) {
        for held in &self.held {
            // A block's columns are contiguous (one Jacobian per block).
            let Some(first) = hcols.iter().position(|&(j, _)| jacobians[j].block == held.block) else { continue };
            let dof = held.projector.nrows();
            let projector = MatRef::from_column_major_slice(held.projector.as_slice(), dof, dof);
            let columns = h.as_ref().subcols(first, dof).to_owned();
            matmul(h.as_mut().subcols_mut(first, dof), Accum::Replace, columns.as_ref(), projector, 1.0, Par::Seq);
        }
    }
}
