//! A uniform bucket grid over the floor for "which robots are near this point" queries, so
//! collisions and lidar stay near-linear in the number of robots.

use protocol::buckets::{bounding_box, cell_index, StaticBuckets};
use protocol::{Segment, P2};

/// Points bucketed by cell in one flat array (a counting sort per rebuild), each with its
/// position, so a query reads a few contiguous runs of memory and no one else's state.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: P2,
    cell: f64,
    cols: usize,
    rows: usize,
    /// `entries[starts[c]..starts[c + 1]]`: the points of cell `c`, by index.
    starts: Vec<u32>,
    entries: Vec<(u32, P2)>,
    /// Scratch: each point's cell and position.
    pending: Vec<(u32, P2)>,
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
            starts: vec![0; cols * rows + 1],
            entries: Vec::new(),
            pending: Vec::new(),
        }
    }

    fn coords(&self, p: &P2) -> (usize, usize) {
        (
            cell_index((p.x - self.origin.x) / self.cell, self.cols),
            cell_index((p.y - self.origin.y) / self.cell, self.rows),
        )
    }

    /// Holds exactly `points` (point `i` with index `i`) from now on.
    pub fn rebuild(&mut self, points: impl Iterator<Item = P2>) {
        self.pending.clear();
        self.starts.fill(0);
        for p in points {
            let (c, r) = self.coords(&p);
            let cell = r * self.cols + c;
            self.pending.push((cell as u32, p));
            self.starts[cell + 1] += 1;
        }
        let cells = self.cols * self.rows;
        for c in 0..cells {
            self.starts[c + 1] += self.starts[c];
        }
        // Each point to its cell's next free slot; that moves every start to the next cell's,
        // so they are shifted back after.
        self.entries.resize(self.pending.len(), (0, P2::origin()));
        for (i, &(cell, p)) in self.pending.iter().enumerate() {
            let slot = &mut self.starts[cell as usize];
            self.entries[*slot as usize] = (i as u32, p);
            *slot += 1;
        }
        self.starts.copy_within(0..cells, 1);
        self.starts[0] = 0;
    }

    /// Calls `f` with the index and position of every point whose cell overlaps the square of
    /// half-side `radius` around `p` (a superset of the points within `radius`; callers check
    /// the distance).
    pub fn for_each_near(&self, p: &P2, radius: f64, mut f: impl FnMut(usize, &P2)) {
        if radius.is_nan() || radius < 0.0 {
            return;
        }
        let (c0, r0) = self.coords(&P2::new(p.x - radius, p.y - radius));
        let (c1, r1) = self.coords(&P2::new(p.x + radius, p.y + radius));
        for r in r0..=r1 {
            // A row's cells are contiguous: one run of entries.
            let (from, to) = (
                self.starts[r * self.cols + c0],
                self.starts[r * self.cols + c1 + 1],
            );
            for (i, q) in &self.entries[from as usize..to as usize] {
                f(*i as usize, q);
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

    /// The cell holding `p`: every point of it has the same [`WallIndex::near`].
    pub fn cell_of(&self, p: &P2) -> usize {
        self.buckets.cell_of(p)
    }

    /// [`WallIndex::near`] any point of `cell`.
    pub fn in_cell(&self, cell: usize) -> &[u32] {
        self.buckets.in_cell(cell)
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
        // Twice: a rebuild forgets what the last one held.
        g.rebuild(pts.iter().map(|p| P2::new(10.0 - p.x, p.y)));
        g.rebuild(pts.iter().copied());
        for q in [P2::new(4.2, 5.1), P2::new(0.0, 0.0), P2::new(9.9, 3.0)] {
            let mut near = Vec::new();
            g.for_each_near(&q, 1.5, |i, p| {
                assert_eq!(*p, pts[i], "the position of point {i}");
                near.push(i);
            });
            for (i, p) in pts.iter().enumerate() {
                if (p - q).norm() <= 1.5 {
                    assert!(near.contains(&i), "point {i} near {q:?}");
                }
            }
            let mut unique = near.clone();
            unique.sort_unstable();
            unique.dedup();
            assert_eq!(unique.len(), near.len(), "each point once");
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
