//! Typed, generational handles to state blocks.
//!
//! A handle is a slot number plus the generation of the block that lived
//! there when the handle was made. Removing a block bumps the slot's generation,
//! so an old handle fails loudly (`FilterError::StaleHandle`) instead of silently
//! reaching whichever block reuses the slot.

use std::fmt;
use std::hash::{Hash, Hasher};
use std::marker::PhantomData;

/// Handle to a block of manifold type `M`.
pub struct BlockId<M> {
    pub(crate) slot: u32,
    pub(crate) generation: u32,
    _type: PhantomData<fn() -> M>,
}

/// Handle to a block of any type, for lists of heterogeneous blocks
/// (a model's Jacobian blocks, a clone's sources).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct AnyBlockId {
    pub(crate) slot: u32,
    pub(crate) generation: u32,
}

impl<M> BlockId<M> {
    pub(crate) fn new(slot: u32, generation: u32) -> Self {
        BlockId { slot, generation, _type: PhantomData }
    }

    /// The untyped handle to the same block.
    pub fn any(self) -> AnyBlockId {
        AnyBlockId { slot: self.slot, generation: self.generation }
    }
}

impl AnyBlockId {
    /// Reinterprets this handle as typed. The type is checked at every access,
    /// so a wrong `M` gives `FilterError::TypeMismatch`, never a wrong value.
    pub fn typed<M>(self) -> BlockId<M> {
        BlockId::new(self.slot, self.generation)
    }
}

impl<M> From<BlockId<M>> for AnyBlockId {
    fn from(id: BlockId<M>) -> Self {
        id.any()
    }
}

impl<M> Clone for BlockId<M> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M> Copy for BlockId<M> {}
impl<M> PartialEq for BlockId<M> {
    fn eq(&self, o: &Self) -> bool {
        self.slot == o.slot && self.generation == o.generation
    }
}
impl<M> Eq for BlockId<M> {}
impl<M> Hash for BlockId<M> {
    fn hash<H: Hasher>(&self, h: &mut H) {
        self.any().hash(h)
    }
}
impl<M> fmt::Debug for BlockId<M> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}.{}", self.slot, self.generation)
    }
}
impl fmt::Debug for AnyBlockId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}.{}", self.slot, self.generation)
    }
}
impl fmt::Display for AnyBlockId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{}.{}", self.slot, self.generation)
    }
}
