//! Neighbour search for collision avoidance that costs O(vessels), not O(vessels²).
//!
//! [`NeighbourGrid`] is a uniform grid of square cells of side `cell` (the detection radius
//! r₃) stored as a spatial hash: each cell (c_x, c_y) maps to one of B buckets, B the power of
//! two ≥ 2N, and a counting sort lays the vessels out bucket by bucket. Every vessel within
//! `cell` of a point lies in the 3 × 3 block of cells around it, so a query visits at most
//! nine buckets; vessels of other cells that share a bucket are skipped by their cell
//! coordinates. Rebuilding reuses the buffers: once they have grown to the fleet's size a
//! rebuild and every query allocate nothing.

use petrel_core::Vec2;

/// A spatial hash of vessel positions, rebuilt every control step.
#[derive(Debug, Clone, Default)]
pub struct NeighbourGrid {
    cell: f64,
    mask: usize,
    /// Start of each bucket in `order` (length buckets + 1).
    start: Vec<usize>,
    /// Fill cursor per bucket during a rebuild.
    cursor: Vec<usize>,
    /// (vessel index, cell), bucket by bucket: a query scans contiguous memory.
    order: Vec<(usize, (i64, i64))>,
    /// Cell coordinates of each vessel, in index order (used while rebuilding).
    cells: Vec<(i64, i64)>,
}

impl NeighbourGrid {
    /// An empty grid with cells of side `cell` (m); non-positive or non-finite sides are
    /// replaced by 1 m.
    pub fn new(cell: f64) -> Self {
        Self {
            cell: if cell.is_finite() && cell > 0.0 {
                cell
            } else {
                1.0
            },
            ..Self::default()
        }
    }

    /// The cell side (m).
    pub fn cell(&self) -> f64 {
        self.cell
    }

    fn cell_of(&self, p: &Vec2) -> (i64, i64) {
        // Positions are validated finite; far-away values saturate, which only merges cells.
        (
            (p.x / self.cell).floor() as i64,
            (p.y / self.cell).floor() as i64,
        )
    }

    fn bucket(&self, (cx, cy): (i64, i64)) -> usize {
        // Teschner et al.'s spatial hash primes.
        let h = (cx.wrapping_mul(73_856_093) ^ cy.wrapping_mul(19_349_663)) as u64;
        (h as usize) & self.mask
    }

    /// Re-indexes the grid for `positions` (m). O(N + buckets).
    pub fn rebuild(&mut self, positions: impl ExactSizeIterator<Item = Vec2>) {
        let n = positions.len();
        let buckets = (2 * n).next_power_of_two().max(16);
        self.mask = buckets - 1;
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        self.cells.clear();
        for p in positions {
            let c = self.cell_of(&p);
            self.cells.push(c);
            let b = self.bucket(c);
            self.start[b + 1] += 1;
        }
        for b in 0..buckets {
            self.start[b + 1] += self.start[b];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..buckets]);
        self.order.clear();
        self.order.resize(n, (0, (0, 0)));
        for i in 0..n {
            let c = self.cells[i];
            let b = self.bucket(c);
            self.order[self.cursor[b]] = (i, c);
            self.cursor[b] += 1;
        }
    }

    /// Calls `visit` once for every indexed vessel whose cell is within one cell of `p`'s —
    /// a superset of the vessels within `cell` of `p` (the caller checks the distance). The
    /// order is unspecified.
    pub fn for_each_candidate(&self, p: &Vec2, mut visit: impl FnMut(usize)) {
        if self.order.is_empty() {
            return;
        }
        let (cx, cy) = self.cell_of(p);
        let mut seen = [usize::MAX; 9];
        let mut k = 0;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let b = self.bucket((cx + dx, cy + dy));
                if seen[..k].contains(&b) {
                    continue;
                }
                seen[k] = b;
                k += 1;
                for &(j, (jx, jy)) in &self.order[self.start[b]..self.start[b + 1]] {
                    if (jx - cx).abs() <= 1 && (jy - cy).abs() <= 1 {
                        visit(j);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use petrel_core::rng::SplitMix64;

    #[test]
    fn finds_exactly_the_vessels_in_range_once_each() {
        let mut rng = SplitMix64::new(3);
        for n in [0usize, 1, 7, 200, 1500] {
            let pts: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.uniform(-30.0, 30.0), rng.uniform(-30.0, 30.0)))
                .collect();
            let mut grid = NeighbourGrid::new(2.0);
            grid.rebuild(pts.iter().copied());
            for (i, p) in pts.iter().enumerate().take(100) {
                let mut found = Vec::new();
                grid.for_each_candidate(p, |j| {
                    if j != i && (pts[j] - p).norm() <= 2.0 {
                        found.push(j);
                    }
                });
                found.sort_unstable();
                let before = found.len();
                found.dedup();
                assert_eq!(before, found.len(), "a candidate was visited twice");
                let brute: Vec<usize> = (0..n)
                    .filter(|&j| j != i && (pts[j] - p).norm() <= 2.0)
                    .collect();
                assert_eq!(found, brute, "n = {n}, vessel {i}");
            }
        }
    }
}
