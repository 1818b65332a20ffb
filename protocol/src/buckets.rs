//! A static bucket grid: items (walls, locations) listed under every cell their box overlaps, in
//! one flat array, so "what may be near this point" is one slice lookup with no allocation,
//! sorting or deduplication, and costs the same on a floor of 10 000 rooms as on one of ten.

use crate::geometry::P2;

#[derive(Debug, Clone, PartialEq)]
pub struct StaticBuckets {
    lo: P2,
    cell: f64,
    cols: usize,
    rows: usize,
    /// `items[starts[c]..starts[c + 1]]` are the items of cell `c`, ascending.
    starts: Vec<u32>,
    items: Vec<u32>,
}

/// An axis-aligned box `(min, max)`.
pub type Aabb = (P2, P2);

/// At most this many cells: a huge sparse floor gets coarser cells rather than gigabytes.
const MAX_CELLS: usize = 1 << 22;

impl StaticBuckets {
    /// Buckets of side about `cell` over `[lo, hi]` holding item `i` (its index in `boxes`) in
    /// every cell its box overlaps. Points outside `[lo, hi]` fall in the border cells.
    pub fn new(lo: P2, hi: P2, cell: f64, boxes: &[Aabb]) -> StaticBuckets {
        let span = |a: f64, b: f64| {
            if (b - a).is_finite() {
                (b - a).max(0.0)
            } else {
                0.0
            }
        };
        let (w, h) = (span(lo.x, hi.x), span(lo.y, hi.y));
        let mut cell = if cell.is_finite() && cell > 0.0 {
            cell
        } else {
            1.0
        };
        while (w / cell).ceil().max(1.0) * (h / cell).ceil().max(1.0) > MAX_CELLS as f64 {
            cell *= 2.0;
        }
        let cols = ((w / cell).ceil() as usize).max(1);
        let rows = ((h / cell).ceil() as usize).max(1);
        let mut grid = StaticBuckets {
            lo,
            cell,
            cols,
            rows,
            starts: vec![0; cols * rows + 1],
            items: Vec::new(),
        };
        // Two passes: count per cell, then fill; items go in ascending order within each cell.
        let mut counts = vec![0u32; cols * rows];
        for b in boxes {
            grid.for_cells(b, |c| counts[c] += 1);
        }
        for (c, n) in counts.iter().enumerate() {
            grid.starts[c + 1] = grid.starts[c] + n;
        }
        let mut next: Vec<u32> = grid.starts[..cols * rows].to_vec();
        grid.items = vec![0; grid.starts[cols * rows] as usize];
        for (i, b) in boxes.iter().enumerate() {
            let mut put = Vec::new();
            grid.for_cells(b, |c| put.push(c));
            for c in put {
                grid.items[next[c] as usize] = i as u32;
                next[c] += 1;
            }
        }
        grid
    }

    #[inline] // hot in the world's step and sensing, another crate
    fn coords(&self, p: &P2) -> (usize, usize) {
        (
            cell_index((p.x - self.lo.x) / self.cell, self.cols),
            cell_index((p.y - self.lo.y) / self.cell, self.rows),
        )
    }

    fn for_cells(&self, (min, max): &Aabb, mut f: impl FnMut(usize)) {
        let (c0, r0) = self.coords(min);
        let (c1, r1) = self.coords(max);
        for r in r0..=r1 {
            for c in c0..=c1 {
                f(r * self.cols + c);
            }
        }
    }

    /// The items whose box overlaps the cell holding `p` (a superset of those whose box holds
    /// `p`), ascending.
    #[inline] // hot in the world's step and sensing, another crate
    pub fn at(&self, p: &P2) -> &[u32] {
        self.in_cell(self.cell_of(p))
    }

    /// The cell holding `p` (points outside are clamped to the border cells).
    #[inline]
    pub fn cell_of(&self, p: &P2) -> usize {
        let (c, r) = self.coords(p);
        r * self.cols + c
    }

    /// The items listed in `cell` (a cell of [`StaticBuckets::cell_of`]), ascending.
    #[inline]
    pub fn in_cell(&self, cell: usize) -> &[u32] {
        &self.items[self.starts[cell] as usize..self.starts[cell + 1] as usize]
    }
}

/// The cell of a coordinate `v` measured in cells from the grid's origin, clamped to `0..n`
/// (not finite: 0). The floor by truncation: libm's `floor` is a call on baseline x86-64.
#[inline] // hot in the world's step and sensing, another crate
pub fn cell_index(v: f64, n: usize) -> usize {
    if !v.is_finite() || v < 0.0 {
        return 0;
    }
    // v >= 0: truncation is the floor; `as` saturates what is too big.
    (v as usize).min(n - 1)
}

/// The box of `points` grown by `margin` on every side.
pub fn bounding_box(points: impl IntoIterator<Item = P2>, margin: f64) -> Aabb {
    let mut lo = P2::new(f64::INFINITY, f64::INFINITY);
    let mut hi = P2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for p in points {
        lo = P2::new(lo.x.min(p.x), lo.y.min(p.y));
        hi = P2::new(hi.x.max(p.x), hi.y.max(p.y));
    }
    (
        P2::new(lo.x - margin, lo.y - margin),
        P2::new(hi.x + margin, hi.y + margin),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_box_holding_a_point_is_listed_at_it() {
        let boxes: Vec<Aabb> = (0..300)
            .map(|i| {
                let x = (i * 37 % 101) as f64 / 5.0;
                let y = (i * 53 % 97) as f64 / 5.0;
                let s = (i % 7) as f64 * 0.4;
                (P2::new(x, y), P2::new(x + s, y + s * 0.5))
            })
            .collect();
        let g = StaticBuckets::new(P2::new(0.0, 0.0), P2::new(23.0, 22.0), 1.3, &boxes);
        for k in 0..2000 {
            let p = P2::new((k * 31 % 230) as f64 / 10.0, (k * 17 % 220) as f64 / 10.0);
            let listed = g.at(&p);
            assert!(
                listed.windows(2).all(|w| w[0] < w[1]),
                "ascending, no repeats"
            );
            for (i, (a, b)) in boxes.iter().enumerate() {
                if (a.x..=b.x).contains(&p.x) && (a.y..=b.y).contains(&p.y) {
                    assert!(listed.contains(&(i as u32)), "box {i} holds {p:?}");
                }
            }
        }
    }

    #[test]
    fn a_vast_floor_gets_coarser_cells_not_gigabytes() {
        let g = StaticBuckets::new(P2::new(0.0, 0.0), P2::new(1e7, 1e7), 0.01, &[]);
        assert!(g.cols * g.rows <= MAX_CELLS);
        assert!(g.at(&P2::new(f64::NAN, 5.0)).is_empty());
    }
}
