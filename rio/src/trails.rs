//! Trails: 3D points tracked across consecutive scans (paper section III).
//!
//! A trail is the list of detections of one (presumed static) scatterer, each
//! tagged with the clone of the pose at which it was seen. Life of a trail:
//!
//! * **start**: a detection of the current scan that matched no landmark and no trail
//!   starts a trail with one point, anchored at the current scan's clone;
//! * **grow**: when the trail's newest point, predicted into the current radar frame,
//!   matches a detection, every point of the trail whose clone is still in the FIFO
//!   yields a trail-distance update (eq. 3, 5) with the detection's range, and the
//!   detection is appended;
//! * **lose anchors**: points whose clone has left the FIFO are dropped (they can no
//!   longer be predicted); a trail whose newest point lost its clone ends;
//! * **end**: a trail not matched in a scan ends (the paper's trails are consecutive);
//! * **promote**: a trail detected in `promote_after` consecutive scans becomes a
//!   persistent landmark and leaves the trail set.

use nalgebra::Vector3;

/// One detection of a trail: where it was, in the radar frame of the scan whose clone
/// has sequence number `clone_seq`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrailPoint {
    pub clone_seq: u64,
    /// Radar frame, m.
    pub point: Vector3<f64>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Trail {
    pub id: u64,
    /// Oldest first; only points whose clone is still in the FIFO.
    pub points: Vec<TrailPoint>,
    /// Consecutive scans in which the trail was detected (including dropped old points).
    pub detections: usize,
}

impl Trail {
    pub fn newest(&self) -> &TrailPoint {
        self.points.last().expect("a trail always has a point")
    }
}

/// The set of active trails.
#[derive(Clone, Debug, Default)]
pub struct Trails {
    trails: Vec<Trail>,
    next_id: u64,
}

impl Trails {
    pub fn len(&self) -> usize {
        self.trails.len()
    }

    pub fn is_empty(&self) -> bool {
        self.trails.is_empty()
    }

    pub fn iter(&self) -> impl Iterator<Item = &Trail> {
        self.trails.iter()
    }

    pub fn get(&self, index: usize) -> &Trail {
        &self.trails[index]
    }

    /// One scan's bookkeeping. `matches` pairs trail indices (as in [`iter`](Self::iter))
    /// with detections; `unmatched` are the detections that start new trails;
    /// `clone_seq` is the current scan's clone; points with clone sequence numbers
    /// below `oldest_live_seq` have left the FIFO.
    pub fn advance(
        &mut self,
        matches: &[(usize, Vector3<f64>)],
        unmatched: impl IntoIterator<Item = Vector3<f64>>,
        clone_seq: u64,
        oldest_live_seq: u64,
    ) {
        let mut matched: Vec<Option<Vector3<f64>>> = vec![None; self.trails.len()];
        for (t, p) in matches {
            matched[*t] = Some(*p);
        }
        let old = std::mem::take(&mut self.trails);
        for (mut trail, m) in old.into_iter().zip(matched) {
            let Some(point) = m else { continue }; // not re-detected: the trail ends
            trail.points.retain(|p| p.clone_seq >= oldest_live_seq);
            trail.points.push(TrailPoint { clone_seq, point });
            trail.detections += 1;
            self.trails.push(trail);
        }
        for point in unmatched {
            self.trails.push(Trail { id: self.next_id, points: vec![TrailPoint { clone_seq, point }], detections: 1 });
            self.next_id += 1;
        }
    }

    /// Removes and returns the trails detected in at least `detections` consecutive scans.
    pub fn take_promotable(&mut self, detections: usize) -> Vec<Trail> {
        let (promote, keep): (Vec<Trail>, Vec<Trail>) =
            std::mem::take(&mut self.trails).into_iter().partition(|t| t.detections >= detections);
        self.trails = keep;
        promote
    }

    /// Puts back trails taken with [`take_promotable`](Self::take_promotable) and not
    /// promoted after all.
    pub fn restore(&mut self, trails: Vec<Trail>) {
        self.trails.extend(trails);
    }

    /// Drops every trail (e.g. after the clone FIFO was cleared).
    pub fn clear(&mut self) {
        self.trails.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trails_start_grow_lose_anchors_end_and_promote() {
        let mut trails = Trails::default();
        let p = Vector3::new(1.0, 0.0, 0.0);
        trails.advance(&[], [p, p * 2.0], 0, 0);
        assert_eq!(trails.len(), 2);
        // Scan 1: trail 0 re-detected, trail 1 not: it ends.
        trails.advance(&[(0, p)], [], 1, 0);
        assert_eq!(trails.len(), 1);
        assert_eq!(trails.get(0).points.len(), 2);
        // Scans 2..=4 with a FIFO of 3 clones: points older than the FIFO are dropped.
        for seq in 2..=4 {
            trails.advance(&[(0, p)], [], seq, seq.saturating_sub(2));
        }
        let t = trails.get(0);
        assert_eq!(t.detections, 5);
        assert_eq!(t.points.iter().map(|p| p.clone_seq).collect::<Vec<_>>(), vec![2, 3, 4]);
        assert_eq!(trails.take_promotable(6).len(), 0);
        assert_eq!(trails.take_promotable(5).len(), 1);
        assert!(trails.is_empty());
    }
}
