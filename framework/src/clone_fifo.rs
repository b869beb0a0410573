//! A FIFO of stochastic clones (Roumeliotis and Burdick, 2002).
//!
//! A clone copies the current values of some source blocks (typically a pose:
//! position and orientation) and exactly their rows and columns of the
//! covariance, so that later measurements relating the past and the present
//! are fused with the right correlations. Clones do not move under
//! propagation. When the FIFO is full, pushing marginalises the oldest clone.

use crate::error::{FilterError, Result};
use crate::filter::Filter;
use crate::manifold::Manifold;
use crate::state::{AnyBlockId, BlockId};
use crate::time::Time;
use nalgebra::DVector;
use std::collections::VecDeque;

/// One clone: the copies of the FIFO's sources, in the sources' order.
#[derive(Clone, Debug, PartialEq)]
pub struct CloneEntry {
    /// The time the clone was taken at.
    pub stamp: Time,
    /// A number that increases by one per clone taken in this FIFO; stable while the clone lives.
    pub seq: u64,
    /// The copies, one per source, in the FIFO's source order.
    pub blocks: Vec<AnyBlockId>,
}

impl CloneEntry {
    /// The copy of source `k`, typed (the type is checked at access).
    pub fn block<M: Manifold>(&self, k: usize) -> BlockId<M> {
        self.blocks[k].typed()
    }
}

/// A bounded FIFO of clones of a fixed set of source blocks.
#[derive(Clone, Debug)]
pub struct CloneFifo {
    name: String,
    sources: Vec<AnyBlockId>,
    capacity: usize,
    clones: VecDeque<CloneEntry>,
    next_seq: u64,
}

impl CloneFifo {
    /// A FIFO cloning `sources` (in this order), holding at most `capacity` clones.
    pub fn new(name: impl Into<String>, sources: &[AnyBlockId], capacity: usize) -> Self {
        CloneFifo {
            name: name.into(),
            sources: sources.to_vec(),
            capacity: capacity.max(1),
            clones: VecDeque::new(),
            next_seq: 0,
        }
    }

    /// The FIFO's name; its clones' blocks are named `name[seq].source`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The blocks each clone copies, in the order of [`CloneEntry::blocks`].
    pub fn sources(&self) -> &[AnyBlockId] {
        &self.sources
    }

    /// The most clones held (at least 1).
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of clones held.
    pub fn len(&self) -> usize {
        self.clones.len()
    }

    /// True when no clone is held.
    pub fn is_empty(&self) -> bool {
        self.clones.is_empty()
    }

    /// Clones the sources now. If the FIFO is full, the oldest clone is marginalised first.
    pub fn push(&mut self, filter: &mut Filter, stamp: Time) -> Result<&CloneEntry> {
        self.push_with(filter, stamp, |filter, sources, names| filter.clone_blocks(sources, names))
    }

    /// Clones the sources at a time the estimated `offset` moves, `rates[k]` the rate of
    /// change of source `k` ([`Filter::clone_blocks_at_offset`]). If the FIFO is full, the
    /// oldest clone is marginalised first.
    pub fn push_at_offset(
        &mut self,
        filter: &mut Filter,
        stamp: Time,
        offset: BlockId<f64>,
        rates: &[DVector<f64>],
    ) -> Result<&CloneEntry> {
        self.push_with(filter, stamp, |filter, sources, names| {
            filter.clone_blocks_at_offset(sources, names, offset, rates)
        })
    }

    fn push_with(
        &mut self,
        filter: &mut Filter,
        stamp: Time,
        clone: impl FnOnce(&mut Filter, &[AnyBlockId], &[String]) -> Result<Vec<AnyBlockId>>,
    ) -> Result<&CloneEntry> {
        if self.clones.len() >= self.capacity {
            self.pop_oldest(filter)?;
        }
        let seq = self.next_seq;
        let names: Vec<String> = self
            .sources
            .iter()
            .map(|s| Ok(format!("{}[{seq}].{}", self.name, filter.state().name(*s)?)))
            .collect::<Result<_>>()?;
        let blocks = clone(filter, &self.sources, &names)?;
        self.next_seq += 1;
        self.clones.push_back(CloneEntry { stamp, seq, blocks });
        Ok(self.clones.back().expect("just pushed"))
    }

    /// Marginalises the oldest clone; returns it (its handles are now stale).
    pub fn pop_oldest(&mut self, filter: &mut Filter) -> Result<Option<CloneEntry>> {
        let Some(old) = self.clones.pop_front() else { return Ok(None) };
        for b in &old.blocks {
            filter.remove(*b)?;
        }
        Ok(Some(old))
    }

    /// Clones from oldest to newest.
    pub fn iter(&self) -> impl DoubleEndedIterator<Item = &CloneEntry> + ExactSizeIterator {
        self.clones.iter()
    }

    /// The most recent clone.
    pub fn newest(&self) -> Option<&CloneEntry> {
        self.clones.back()
    }

    /// The oldest clone, the next to be marginalised.
    pub fn oldest(&self) -> Option<&CloneEntry> {
        self.clones.front()
    }

    /// The clone with sequence number `seq`, if it is still in the FIFO.
    pub fn by_seq(&self, seq: u64) -> Option<&CloneEntry> {
        let first = self.clones.front()?.seq;
        seq.checked_sub(first).and_then(|i| self.clones.get(i as usize))
    }

    /// Marginalises every clone.
    pub fn clear(&mut self, filter: &mut Filter) -> Result<()> {
        while self.pop_oldest(filter)?.is_some() {}
        Ok(())
    }

    /// Checks that every clone's blocks still exist (a block removed behind the FIFO's back
    /// is reported, not silently skipped).
    pub fn validate(&self, filter: &Filter) -> Result<()> {
        for c in &self.clones {
            for b in &c.blocks {
                if !filter.state().contains(*b) {
                    return Err(FilterError::StaleHandle(format!("{b} in clone {} of '{}'", c.seq, self.name)));
                }
            }
        }
        Ok(())
    }
}
