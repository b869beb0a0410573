//! The nominal state: an ordered registry of typed blocks and their error-state layout.
//!
//! Each block has a name, a manifold value, a [`BlockKind`] and, when it is
//! estimated, an offset into the error state. Estimated blocks are laid out in
//! the order they were added; removing one shifts the offsets of those after
//! it. Blocks that are not estimated (fixed parameters, like OpenVINS's
//! calibration switched off) keep their value and have no offset.
//!
//! Structural changes (adding, removing, switching estimation on or off) go
//! through [`Filter`](crate::Filter), which keeps the covariance in step.
//! `State` itself is cheap to clone and is what models read.

mod erased;
mod handle;

pub(crate) use erased::ErasedBlock;
pub use handle::{AnyBlockId, BlockId};

use crate::error::{FilterError, Result};
use crate::manifold::Manifold;
use std::ops::Range;

/// What a block is for; informational (it shows in listings and reports).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockKind {
    /// A block that lives as long as the filter: pose, velocity, biases, calibration.
    Fixed,
    /// A stochastic clone of other blocks (see [`CloneFifo`](crate::CloneFifo)).
    Clone,
    /// A member of a [`LandmarkPool`](crate::LandmarkPool).
    Landmark,
    /// Added by [`Filter::augment`](crate::Filter::augment) outside a pool.
    Augmented,
}

/// A description of one block, as listed by [`State::blocks`].
#[derive(Clone, Debug, PartialEq)]
pub struct BlockInfo {
    /// The block's handle.
    pub id: AnyBlockId,
    /// The name the block was added with.
    pub name: String,
    /// What the block is for.
    pub kind: BlockKind,
    /// Rust type name of the block's manifold (`std::any::type_name`).
    pub type_name: &'static str,
    /// Degrees of freedom: the dimension of the block's tangent space.
    pub dof: usize,
    /// Error-state rows `offset..offset + dof`, or `None` for a fixed parameter.
    pub offset: Option<usize>,
}

#[derive(Clone, Debug)]
struct Entry {
    name: String,
    kind: BlockKind,
    value: Box<dyn ErasedBlock>,
    offset: Option<usize>,
}

#[derive(Clone, Debug)]
struct Slot {
    generation: u32,
    entry: Option<Entry>,
}

/// The nominal values of all blocks and the error-state layout.
#[derive(Clone, Debug, Default)]
pub struct State {
    slots: Vec<Slot>,
    free: Vec<u32>,
    /// Slots of estimated blocks, in error-state order.
    order: Vec<u32>,
    dim: usize,
}

impl State {
    /// An empty state: no blocks, error-state dimension 0.
    pub fn new() -> Self {
        Self::default()
    }

    /// Dimension of the error state (sum of the DOF of estimated blocks).
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of blocks, estimated or not.
    pub fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.entry.is_some()).count()
    }

    /// True when the state has no blocks.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn entry(&self, id: AnyBlockId) -> Result<&Entry> {
        self.slots
            .get(id.slot as usize)
            .filter(|s| s.generation == id.generation)
            .and_then(|s| s.entry.as_ref())
            .ok_or_else(|| FilterError::StaleHandle(id.to_string()))
    }

    fn entry_mut(&mut self, id: AnyBlockId) -> Result<&mut Entry> {
        self.slots
            .get_mut(id.slot as usize)
            .filter(|s| s.generation == id.generation)
            .and_then(|s| s.entry.as_mut())
            .ok_or_else(|| FilterError::StaleHandle(id.to_string()))
    }

    /// True while the block behind `id` exists.
    pub fn contains(&self, id: impl Into<AnyBlockId>) -> bool {
        self.entry(id.into()).is_ok()
    }

    /// The value of a block.
    pub fn get<M: Manifold>(&self, id: BlockId<M>) -> Result<&M> {
        let e = self.entry(id.any())?;
        e.value.as_any().downcast_ref::<M>().ok_or_else(|| FilterError::TypeMismatch {
            name: e.name.clone(),
            actual: e.value.type_name(),
            requested: std::any::type_name::<M>(),
        })
    }

    /// Mutable access to a block's nominal value (process models use this). It does not
    /// touch the covariance.
    pub fn get_mut<M: Manifold>(&mut self, id: BlockId<M>) -> Result<&mut M> {
        let e = self.entry_mut(id.any())?;
        let actual = e.value.type_name();
        // The name is copied only for the error: process models call this every step.
        match e.value.as_any_mut().downcast_mut::<M>() {
            Some(value) => Ok(value),
            None => {
                Err(FilterError::TypeMismatch { name: e.name.clone(), actual, requested: std::any::type_name::<M>() })
            }
        }
    }

    /// Replaces a block's nominal value.
    pub fn set<M: Manifold>(&mut self, id: BlockId<M>, value: M) -> Result<()> {
        if !value.is_valid() {
            return Err(FilterError::NonFinite(format!("new value of block {}", self.name(id)?)));
        }
        *self.get_mut(id)? = value;
        Ok(())
    }

    /// The block's name.
    pub fn name(&self, id: impl Into<AnyBlockId>) -> Result<&str> {
        Ok(&self.entry(id.into())?.name)
    }

    /// What the block is for.
    pub fn kind(&self, id: impl Into<AnyBlockId>) -> Result<BlockKind> {
        Ok(self.entry(id.into())?.kind)
    }

    /// The block's degrees of freedom (its error-state rows when estimated).
    pub fn dof(&self, id: impl Into<AnyBlockId>) -> Result<usize> {
        Ok(self.entry(id.into())?.value.dof())
    }

    /// True for an estimated block, false for a fixed parameter.
    pub fn is_estimated(&self, id: impl Into<AnyBlockId>) -> Result<bool> {
        Ok(self.entry(id.into())?.offset.is_some())
    }

    /// Error-state rows of a block, or `None` if it is a fixed parameter.
    pub fn range(&self, id: impl Into<AnyBlockId>) -> Result<Option<Range<usize>>> {
        let e = self.entry(id.into())?;
        Ok(e.offset.map(|o| o..o + e.value.dof()))
    }

    /// Error-state rows of an estimated block; an error for a fixed parameter.
    pub fn error_range(&self, id: impl Into<AnyBlockId>) -> Result<Range<usize>> {
        let id = id.into();
        self.range(id)?
            .ok_or_else(|| FilterError::NotEstimated(self.entry(id).map(|e| e.name.clone()).unwrap_or_default()))
    }

    /// All blocks: the estimated ones in error-state order, then the fixed parameters.
    pub fn blocks(&self) -> Vec<BlockInfo> {
        let info = |slot: u32| {
            let s = &self.slots[slot as usize];
            let e = s.entry.as_ref().expect("listed slot holds a block");
            BlockInfo {
                id: AnyBlockId { slot, generation: s.generation },
                name: e.name.clone(),
                kind: e.kind,
                type_name: e.value.type_name(),
                dof: e.value.dof(),
                offset: e.offset,
            }
        };
        let mut out: Vec<BlockInfo> = self.order.iter().map(|&s| info(s)).collect();
        for (slot, s) in self.slots.iter().enumerate() {
            if matches!(&s.entry, Some(e) if e.offset.is_none()) {
                out.push(info(slot as u32));
            }
        }
        out
    }

    /// Handles of the estimated blocks in error-state order.
    pub fn estimated_blocks(&self) -> Vec<AnyBlockId> {
        self.order.iter().map(|&s| AnyBlockId { slot: s, generation: self.slots[s as usize].generation }).collect()
    }

    /// Injects an error-state correction into every estimated block: `x ← x ⊞ dx`.
    pub fn boxplus_all(&mut self, dx: &[f64]) -> Result<()> {
        if dx.len() != self.dim {
            return Err(FilterError::dim("error-state correction", self.dim, dx.len()));
        }
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(FilterError::NonFinite("error-state correction".into()));
        }
        for &slot in &self.order {
            let e = self.slots[slot as usize].entry.as_mut().expect("ordered slot holds a block");
            let o = e.offset.expect("ordered block is estimated");
            let d = e.value.dof();
            e.value.boxplus_in_place(&dx[o..o + d]);
        }
        Ok(())
    }

    /// `x_b ← x_b ⊞ delta` for one block (estimated or not).
    pub fn boxplus_block(&mut self, id: impl Into<AnyBlockId>, delta: &[f64]) -> Result<()> {
        let e = self.entry_mut(id.into())?;
        if delta.len() != e.value.dof() {
            return Err(FilterError::dim(format!("perturbation of block '{}'", e.name), e.value.dof(), delta.len()));
        }
        e.value.boxplus_in_place(delta);
        Ok(())
    }

    /// `self ⊟ other` over the estimated blocks, for two states with the same layout
    /// (e.g. an estimate and its truth, or a state and its perturbed copy).
    pub fn boxminus(&self, other: &State) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.dim];
        for &slot in &self.order {
            let a = self.slots[slot as usize].entry.as_ref().expect("ordered slot holds a block");
            let b = other
                .slots
                .get(slot as usize)
                .filter(|s| s.generation == self.slots[slot as usize].generation)
                .and_then(|s| s.entry.as_ref())
                .ok_or_else(|| FilterError::StaleHandle(format!("'{}' in the other state", a.name)))?;
            let o = a.offset.expect("ordered block is estimated");
            if b.offset != Some(o) || !a.value.boxminus_erased(b.value.as_ref(), &mut out[o..o + a.value.dof()]) {
                return Err(FilterError::dim(format!("layout of block '{}'", a.name), "same layout", "different"));
            }
        }
        Ok(out)
    }

    /// All values valid (finite, normalised).
    pub fn is_valid(&self) -> bool {
        self.slots.iter().filter_map(|s| s.entry.as_ref()).all(|e| e.value.is_valid())
    }

    /// Whether the values of the blocks `ids` are valid (finite, on their manifold): what a
    /// process step that moved only them has to check.
    pub fn are_valid(&self, ids: &[AnyBlockId]) -> Result<bool> {
        for &id in ids {
            if !self.entry(id)?.value.is_valid() {
                return Ok(false);
            }
        }
        Ok(true)
    }

    pub(crate) fn reset_jacobian(&self, id: AnyBlockId, delta: &[f64], out: &mut [f64]) -> Result<bool> {
        Ok(self.entry(id)?.value.reset_jacobian(delta, out))
    }

    pub(crate) fn erased_value(&self, id: AnyBlockId) -> Result<Box<dyn ErasedBlock>> {
        Ok(self.entry(id)?.value.clone_box())
    }

    /// Copies of some blocks' values, to roll back a failed process step.
    pub(crate) fn clone_values_of(&self, ids: &[AnyBlockId]) -> Result<Vec<(AnyBlockId, Box<dyn ErasedBlock>)>> {
        ids.iter().map(|&id| Ok((id, self.entry(id)?.value.clone_box()))).collect()
    }

    /// The values of `ids` copied into `saved`, reusing its boxes where it already holds
    /// these blocks (the propagation's rollback copy, taken every IMU step).
    pub(crate) fn copy_values_into(
        &self,
        ids: &[AnyBlockId],
        saved: &mut Vec<(AnyBlockId, Box<dyn ErasedBlock>)>,
    ) -> Result<()> {
        let reusable = saved.len() == ids.len() && saved.iter().zip(ids).all(|((a, _), b)| a == b);
        if reusable {
            for (id, value) in saved.iter_mut() {
                if !value.assign_from(self.entry(*id)?.value.as_ref()) {
                    *value = self.entry(*id)?.value.clone_box();
                }
            }
            return Ok(());
        }
        *saved = self.clone_values_of(ids)?;
        Ok(())
    }

    pub(crate) fn restore_values(&mut self, saved: &mut Vec<(AnyBlockId, Box<dyn ErasedBlock>)>) {
        for (id, v) in saved.drain(..) {
            if let Ok(e) = self.entry_mut(id) {
                e.value = v;
            }
        }
    }

    /// Adds a block; estimated blocks go to the end of the error state.
    pub(crate) fn insert(
        &mut self,
        name: String,
        kind: BlockKind,
        value: Box<dyn ErasedBlock>,
        estimated: bool,
    ) -> AnyBlockId {
        let offset = estimated.then_some(self.dim);
        if estimated {
            self.dim += value.dof();
        }
        let entry = Entry { name, kind, value, offset };
        let slot = match self.free.pop() {
            Some(s) => {
                self.slots[s as usize].entry = Some(entry);
                s
            }
            None => {
                self.slots.push(Slot { generation: 0, entry: Some(entry) });
                (self.slots.len() - 1) as u32
            }
        };
        if estimated {
            self.order.push(slot);
        }
        AnyBlockId { slot, generation: self.slots[slot as usize].generation }
    }

    /// Removes a block and invalidates every handle to it. Returns the error-state
    /// range it occupied, if it was estimated.
    pub(crate) fn remove(&mut self, id: AnyBlockId) -> Result<Option<Range<usize>>> {
        let range = self.range(id)?;
        if range.is_some() {
            self.take_out_of_error_state(id.slot);
        }
        let slot = &mut self.slots[id.slot as usize];
        slot.entry = None;
        slot.generation = slot.generation.wrapping_add(1);
        self.free.push(id.slot);
        Ok(range)
    }

    /// Marks a block as not estimated; returns the range it occupied.
    pub(crate) fn stop_estimating(&mut self, id: AnyBlockId) -> Result<Range<usize>> {
        let r = self.error_range(id)?;
        self.take_out_of_error_state(id.slot);
        Ok(r)
    }

    /// Marks a fixed parameter as estimated, at the end of the error state.
    pub(crate) fn start_estimating(&mut self, id: AnyBlockId) -> Result<Range<usize>> {
        let dim = self.dim;
        let e = self.entry_mut(id)?;
        if e.offset.is_some() {
            return Err(FilterError::AlreadyEstimated(e.name.clone()));
        }
        e.offset = Some(dim);
        let d = e.value.dof();
        self.dim += d;
        self.order.push(id.slot);
        Ok(dim..dim + d)
    }

    fn take_out_of_error_state(&mut self, slot: u32) {
        let pos = self.order.iter().position(|&s| s == slot).expect("estimated block is ordered");
        self.order.remove(pos);
        let e = self.slots[slot as usize].entry.as_mut().expect("slot holds a block");
        let removed = e.value.dof();
        e.offset = None;
        self.dim -= removed;
        // Re-assign offsets of the blocks after it.
        for &s in &self.order[pos..] {
            let e = self.slots[s as usize].entry.as_mut().expect("ordered slot holds a block");
            e.offset = e.offset.map(|o| o - removed);
        }
    }
}
