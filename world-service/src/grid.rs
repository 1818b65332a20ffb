//! A uniform bucket grid over the floor for "which robots are near this point" queries, so
//! collisions and lidar stay near-linear in the number of robots.

use protocol::buckets::{bounding_box, cell_index, StaticBuckets};
use protocol::{Segment, P2};

#[derive(Debug, Clone)]
pub struct Grid {
    origin: P2,
    cell: f64,
    cols: usize,
    rows: usize,
    buckets: Vec<Vec<usize>>,
}

impl Grid {
    /// A grid covering `[lo, hi]` (points outside are clamped to the border cells).
    pub fn new(lo: P2, hi: P2, cell: f64) -> Grid {
        let cols = (((hi.x - lo.x) / cell).ceil() as usize).max(1);
        let rows = (((hi.y - lo.y) / cell).ceil() as usize).max(1);
        Grid {
            origin: lo,
            cell,
            cols,
            rows,
            buckets: vec![Vec::new(); cols * rows],
        }
    }

    fn coords(&self, p: &P2) -> (usize, usize) {
        (
            cell_index((p.x - self.origin.x) / self.cell, self.cols),
            cell_index((p.y - self.origin.y) / self.cell, self.rows),
        )
    }

    pub fn rebuild(&mut self, points: impl Iterator<Item = P2>) {
        for b in &mut self.buckets {
            b.clear();
        }
        for (i, p) in points.enumerate() {
            let (c, r) = self.coords(&p);
            self.buckets[r * self.cols + c].push(i);
        }
    }

    /// Add one point with index `i` (for incremental building).
    pub fn insert(&mut self, i: usize, p: P2) {
        let (c, r) = self.coords(&p);
        self.buckets[r * self.cols + c].push(i);
    }

    /// Calls `f` with every index whose bucket overlaps the square of half-side `radius` around
    /// `p` (a superset of the points within `radius`; callers check the distance).
    pub fn for_each_near(&self, p: &P2, radius: f64, mut f: impl FnMut(usize)) {
        let (c0, r0) = self.coords(&P2::new(p.x - radius, p.y - radius));
        let (c1, r1) = self.coords(&P2::new(p.x + radius, p.y + radius));
        for r in r0..=r1 {
            for c in c0..=c1 {
                for &i in &self.buckets[r * self.cols + c] {
                    f(i);
                }
            }
        }
    }
}

/// Static walls listed under every cell from which they may come within `reach`, so a robot
/// checks only the walls near it (a big floor has thousands) with one slice lookup.
#[derive(Debug, Clone)]
pub struct WallIndex {
    buckets: StaticBuckets,
}

impl WallIndex {
    pub fn new(lo: P2, hi: P2, cell: f64, walls: &[Segment], reach: f64) -> WallIndex {
        let boxes: Vec<_> = walls
            .iter()
            .map(|w| bounding_box([w.a, w.b], reach))
            .collect();
        WallIndex {
            buckets: StaticBuckets::new(lo, hi, cell, &boxes),
        }
    }

    /// Indices of the walls that may come within `reach` of `p` (a superset: callers check the
    /// distance), ascending.
    pub fn near(&self, p: &P2) -> &[u32] {
        self.buckets.at(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_every_point_within_radius() {
        let pts: Vec<P2> = (0..200)
            .map(|i| P2::new((i * 37 % 101) as f64 / 10.0, (i * 53 % 97) as f64 / 10.0))
            .collect();
        let mut g = Grid::new(P2::new(0.0, 0.0), P2::new(10.0, 10.0), 0.7);
        g.rebuild(pts.iter().copied());
        let q = P2::new(4.2, 5.1);
        let mut near = Vec::new();
        g.for_each_near(&q, 1.5, |i| near.push(i));
        for (i, p) in pts.iter().enumerate() {
            if (p - q).norm() <= 1.5 {
                assert!(near.contains(&i));
            }
        }
    }

    #[test]
    fn wall_index_lists_every_wall_within_reach() {
        let walls = vec![
            Segment::new(P2::new(0.0, 5.0), P2::new(10.0, 5.0)),
            Segment::new(P2::new(9.0, 0.0), P2::new(9.0, 1.0)),
            Segment::new(P2::new(3.0, 3.0), P2::new(7.0, 8.0)),
        ];
        let idx = WallIndex::new(P2::new(0.0, 0.0), P2::new(10.0, 10.0), 0.7, &walls, 0.3);
        assert!(idx.near(&P2::new(5.5, 5.2)).contains(&0));
        assert!(idx.near(&P2::new(9.5, 0.5)).contains(&1));
        for k in 0..10_000 {
            let p = P2::new((k % 100) as f64 / 10.0, (k / 100) as f64 / 10.0);
            for (i, w) in walls.iter().enumerate() {
                if w.distance_to(&p) <= 0.3 {
                    assert!(idx.near(&p).contains(&(i as u32)), "wall {i} at {p:?}");
                }
            }
        }
    }
}
