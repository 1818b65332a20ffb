//! The walls near a robot, copied next to its state. The physics and a cruising robot's scan
//! read them every step; on a big floor an index lookup per step is a cache miss or two, and a
//! robot stays in one cell of the index for many steps.

use crate::grid::WallIndex;
use protocol::{Segment, P2};

/// Walls kept inline; a cell with more is looked up in the index each time.
const CAPACITY: usize = 8;

#[derive(Debug, Clone)]
pub struct NearWalls {
    /// The index cell they are the walls of.
    cell: usize,
    /// How many of `walls` hold; more than [`CAPACITY`]: too many to keep.
    count: usize,
    walls: [Segment; CAPACITY],
}

impl NearWalls {
    /// The walls of `index` near `p`.
    pub fn at(index: &WallIndex, walls: &[Segment], p: &P2) -> NearWalls {
        let mut near = NearWalls {
            cell: usize::MAX,
            count: 0,
            walls: [Segment::new(P2::origin(), P2::origin()); CAPACITY],
        };
        near.follow(index, walls, p);
        near
    }

    /// Keep the walls near `p` (a lookup only when `p` is in another cell than before).
    pub fn follow(&mut self, index: &WallIndex, walls: &[Segment], p: &P2) {
        let cell = index.cell_of(p);
        if cell == self.cell {
            return;
        }
        let listed = index.in_cell(cell);
        self.cell = cell;
        self.count = listed.len();
        for (kept, &w) in self.walls.iter_mut().zip(listed) {
            *kept = walls[w as usize];
        }
    }

    /// Every wall of the index near the point last followed (a superset of those within the
    /// index's reach of it), or `None` if there are too many to keep here.
    pub fn walls(&self) -> Option<&[Segment]> {
        self.walls.get(..self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_what_the_index_lists_and_gives_up_past_its_capacity() {
        let walls: Vec<Segment> = (0..12)
            .map(|i| {
                let x = 1.0 + 0.01 * i as f64;
                Segment::new(P2::new(x, 0.0), P2::new(x, 3.0))
            })
            .collect();
        let index = WallIndex::new(P2::new(0.0, 0.0), P2::new(10.0, 10.0), 0.5, &walls, 0.5);
        let mut near = NearWalls::at(&index, &walls, &P2::new(5.0, 5.0));
        assert_eq!(near.walls(), Some(&[][..]));
        // Twelve walls near here: more than it keeps.
        near.follow(&index, &walls, &P2::new(1.2, 1.0));
        assert_eq!(near.walls(), None);
        let few = &walls[..3];
        let index = WallIndex::new(P2::new(0.0, 0.0), P2::new(10.0, 10.0), 0.5, few, 0.5);
        let mut near = NearWalls::at(&index, few, &P2::new(1.2, 1.0));
        assert_eq!(near.walls(), Some(few));
        // Into a cell with none, and back.
        near.follow(&index, few, &P2::new(8.0, 1.0));
        assert_eq!(near.walls(), Some(&[][..]));
        near.follow(&index, few, &P2::new(1.2, 1.1));
        assert_eq!(near.walls(), Some(few));
    }
}
