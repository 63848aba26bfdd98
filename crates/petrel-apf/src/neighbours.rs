//! Neighbour search for collision avoidance that costs O(vessels), not O(vessels²).
//!
//! [`NeighbourGrid`] is a uniform grid of square cells of side `cell` (the detection radius
//! r₃): a counting sort lays the vessels out cell by cell. Every vessel within `cell` of a
//! point lies in the 3 × 3 block of cells around it. When the occupied region has at most
//! 4N + 64 cells the grid is dense — cells are numbered row by row, so each of the block's
//! three rows is one contiguous run of vessels — otherwise cells are hashed into 2N buckets
//! (Teschner et al.) and vessels of other cells sharing a bucket are skipped by their cell
//! coordinates. Rebuilding reuses the buffers: once they have grown to the fleet's size a
//! rebuild and every query allocate nothing.

use petrel_core::Vec2;

/// A spatial hash of vessel positions, rebuilt every control step.
#[derive(Debug, Clone, Default)]
pub struct NeighbourGrid {
    cell: f64,
    mask: usize,
    /// Dense layout: (lowest cell x, lowest cell y, width, height) of the occupied region.
    dense: Option<(i64, i64, i64, i64)>,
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
        if let Some((x0, y0, w, _)) = self.dense {
            ((cy - y0) * w + (cx - x0)) as usize
        } else {
            // Teschner et al.'s spatial hash primes.
            let h = (cx.wrapping_mul(73_856_093) ^ cy.wrapping_mul(19_349_663)) as u64;
            (h as usize) & self.mask
        }
    }

    /// Re-indexes the grid for `positions` (m). O(N + buckets).
    pub fn rebuild(&mut self, positions: impl ExactSizeIterator<Item = Vec2>) {
        let n = positions.len();
        self.cells.clear();
        let (mut lo, mut hi) = ((i64::MAX, i64::MAX), (i64::MIN, i64::MIN));
        for p in positions {
            let c = self.cell_of(&p);
            lo = (lo.0.min(c.0), lo.1.min(c.1));
            hi = (hi.0.max(c.0), hi.1.max(c.1));
            self.cells.push(c);
        }
        let (w, h) = (
            hi.0.saturating_sub(lo.0).saturating_add(1),
            hi.1.saturating_sub(lo.1).saturating_add(1),
        );
        // Dense when the occupied region has at most 16N + 64 cells.
        let most = i64::try_from(n)
            .unwrap_or(i64::MAX / 32)
            .saturating_mul(16)
            .saturating_add(64);
        let dense_cells = w.checked_mul(h).filter(|&c| n > 0 && c <= most);
        self.dense = dense_cells.map(|_| (lo.0, lo.1, w, h));
        let buckets =
            dense_cells.map_or_else(|| (2 * n).next_power_of_two().max(16), |c| c as usize);
        self.mask = buckets.next_power_of_two() - 1;
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        for k in 0..n {
            let b = self.bucket(self.cells[k]);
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

    /// The `k`-th vessel index in grid order (cell by cell): visiting vessels in this order
    /// makes consecutive queries touch neighbouring cells.
    ///
    /// # Panics
    /// If `k` is not below the number of indexed vessels.
    pub fn visit_order(&self, k: usize) -> usize {
        self.order[k].0
    }

    /// Calls `visit` once for every indexed vessel whose cell is within one cell of `p`'s —
    /// a superset of the vessels within `cell` of `p` (the caller checks the distance). The
    /// order is unspecified.
    pub fn for_each_candidate(&self, p: &Vec2, mut visit: impl FnMut(usize)) {
        if self.order.is_empty() {
            return;
        }
        let (cx, cy) = self.cell_of(p);
        if let Some((x0, y0, w, h)) = self.dense {
            // Each row of the 3 × 3 block is one contiguous run of cells, hence of vessels.
            let (xa, xb) = ((cx - 1).max(x0), (cx + 1).min(x0 + w - 1));
            if xa > xb {
                return;
            }
            for y in (cy - 1).max(y0)..=(cy + 1).min(y0 + h - 1) {
                let (a, b) = (self.bucket((xa, y)), self.bucket((xb, y)));
                for &(j, _) in &self.order[self.start[a]..self.start[b + 1]] {
                    visit(j);
                }
            }
            return;
        }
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
