//! A bounded pool of landmark blocks with per-landmark bookkeeping.
//!
//! Landmarks enter by augmentation from a measurement (their error depends on
//! the state's error and the measurement noise) and leave by marginalisation.
//! The pool holds a payload `T` per landmark (e.g. when it was last seen); the
//! caller decides whom to evict when it is full.

use crate::error::{FilterError, Result};
use crate::filter::Filter;
use crate::manifold::Manifold;
use crate::state::{AnyBlockId, BlockId, BlockKind};
use nalgebra::{DMatrix, Vector3};

/// A bounded set of landmark blocks of type `M` (R^3 points by default), each with a payload `T`.
#[derive(Clone, Debug)]
pub struct LandmarkPool<T = (), M: Manifold = Vector3<f64>> {
    name: String,
    capacity: usize,
    members: Vec<(BlockId<M>, T)>,
    added: u64,
}

impl<T, M: Manifold> LandmarkPool<T, M> {
    /// An empty pool of at most `capacity` landmarks, whose blocks are named `name[i]`.
    pub fn new(name: impl Into<String>, capacity: usize) -> Self {
        LandmarkPool { name: name.into(), capacity, members: Vec::new(), added: 0 }
    }

    /// The pool's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The most landmarks held.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Number of landmarks held.
    pub fn len(&self) -> usize {
        self.members.len()
    }

    /// True when the pool holds no landmark.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }

    /// True when [`insert`](Self::insert) would fail with `PoolFull`.
    pub fn is_full(&self) -> bool {
        self.members.len() >= self.capacity
    }

    /// Adds a landmark initialised from a measurement:
    /// `δl = Σ_b J_b δx_b + G n`, `n ~ N(0, R)` (see [`Filter::augment`]).
    /// Fails with `PoolFull` when the pool is full: evict first.
    pub fn insert(
        &mut self,
        filter: &mut Filter,
        value: M,
        jacobians: &[(AnyBlockId, DMatrix<f64>)],
        measurement: Option<(&DMatrix<f64>, &DMatrix<f64>)>,
        payload: T,
    ) -> Result<BlockId<M>> {
        if self.is_full() {
            return Err(FilterError::PoolFull { pool: self.name.clone(), capacity: self.capacity });
        }
        let name = format!("{}[{}]", self.name, self.added);
        let id = filter.augment(name, BlockKind::Landmark, value, jacobians, measurement)?;
        self.added += 1;
        self.members.push((id, payload));
        Ok(id)
    }

    /// Marginalises a landmark out of the filter and returns its payload.
    pub fn remove(&mut self, filter: &mut Filter, id: BlockId<M>) -> Result<T> {
        let pos = self
            .members
            .iter()
            .position(|(m, _)| *m == id)
            .ok_or_else(|| FilterError::StaleHandle(format!("{id:?} in pool '{}'", self.name)))?;
        filter.remove(id)?;
        Ok(self.members.remove(pos).1)
    }

    /// Keeps the landmarks for which `keep` is true and marginalises the others.
    pub fn retain(&mut self, filter: &mut Filter, mut keep: impl FnMut(BlockId<M>, &T) -> bool) -> Result<usize> {
        let drop: Vec<BlockId<M>> = self.members.iter().filter(|(id, p)| !keep(*id, p)).map(|(id, _)| *id).collect();
        for id in &drop {
            self.remove(filter, *id)?;
        }
        Ok(drop.len())
    }

    /// The payload of landmark `id`, if it is in this pool.
    pub fn payload(&self, id: BlockId<M>) -> Option<&T> {
        self.members.iter().find(|(m, _)| *m == id).map(|(_, p)| p)
    }

    /// Mutable access to the payload of landmark `id`, if it is in this pool.
    pub fn payload_mut(&mut self, id: BlockId<M>) -> Option<&mut T> {
        self.members.iter_mut().find(|(m, _)| *m == id).map(|(_, p)| p)
    }

    /// Landmarks in insertion order.
    pub fn iter(&self) -> impl Iterator<Item = (BlockId<M>, &T)> {
        self.members.iter().map(|(id, p)| (*id, p))
    }

    /// Landmarks in insertion order, with mutable payloads.
    pub fn iter_mut(&mut self) -> impl Iterator<Item = (BlockId<M>, &mut T)> {
        self.members.iter_mut().map(|(id, p)| (*id, p))
    }

    /// Handles of the landmarks, in insertion order.
    pub fn ids(&self) -> Vec<BlockId<M>> {
        self.members.iter().map(|(id, _)| *id).collect()
    }
}
