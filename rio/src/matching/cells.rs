//! Indices of points hashed into cubic cells of side `h`: the candidates near a point are
//! those of its own cell and the 26 around it, which holds every point within `h` of it.
//! Association (matching::associate) and merging (matching::merge) use it to score only
//! near pairs.

use nalgebra::Vector3;
use std::collections::HashMap;

#[derive(Clone, Debug)]
pub struct Cells {
    h: f64,
    map: HashMap<[i64; 3], Vec<usize>>,
}

impl Cells {
    /// Empty cells of side `h` (finite and positive).
    pub fn new(h: f64) -> Self {
        Cells { h, map: HashMap::new() }
    }

    fn cell(&self, p: &Vector3<f64>) -> [i64; 3] {
        [(p.x / self.h).floor() as i64, (p.y / self.h).floor() as i64, (p.z / self.h).floor() as i64]
    }

    pub fn insert(&mut self, p: &Vector3<f64>, index: usize) {
        let cell = self.cell(p);
        self.map.entry(cell).or_default().push(index);
    }

    /// The indices in `p`'s cell and its neighbours (every index within `h` of `p`, and
    /// some further), in no particular order.
    pub fn near(&self, p: &Vector3<f64>) -> impl Iterator<Item = usize> + '_ {
        let [x, y, z] = self.cell(p);
        (-1..=1)
            .flat_map(move |dx| (-1..=1).flat_map(move |dy| (-1..=1).map(move |dz| [x + dx, y + dy, z + dz])))
            .filter_map(|c| self.map.get(&c))
            .flatten()
            .copied()
    }
}
