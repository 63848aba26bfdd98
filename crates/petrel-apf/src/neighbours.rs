//! Neighbour search for collision avoidance that costs O(vessels), not O(vessels²).
//!
//! [`NeighbourGrid`] is a uniform grid of square cells a hair wider than the search range
//! (the detection radius r₃): a counting sort lays the items out cell by cell, so every item
//! within range of a point lies in the 3 × 3 block of cells around it. The grid keeps a copy
//! of each item (say a vessel's state) in that order: a query then reads contiguous memory
//! instead of gathering from a fleet-sized array. When the occupied region has at most
//! 16N + 64 cells the grid is dense — cells are numbered row by row, so each of the block's
//! three rows is one contiguous run of items — otherwise cells are hashed into 2N buckets
//! (Teschner et al.) and items of other cells sharing a bucket are skipped by their cell
//! coordinates. Rebuilding reuses the buffers: once they have grown to the fleet's size a
//! rebuild and every query allocate nothing. [`PairList`] keeps the pairs a grid finds across
//! steps, for as long as the items stay near where they were.

use petrel_core::Vec2;

/// A spatial hash of items with positions, rebuilt every control step.
#[derive(Debug, Clone)]
pub struct NeighbourGrid<T> {
    /// 1 / cell side (1/m): cells are found by a multiplication, not a division.
    inv_cell: f64,
    mask: usize,
    /// Dense layout: (lowest cell x, lowest cell y, width, height) of the occupied region.
    dense: Option<(i64, i64, i64, i64)>,
    /// Bucket b holds `sorted[start[b]..start[b + 1]]` (length buckets + 2). 32 bits: a
    /// dense grid has up to 16 entries an item, cleared and summed every rebuild, and half
    /// the bytes is half that work.
    start: Vec<u32>,
    /// The items with their cells, bucket by bucket.
    sorted: Vec<(Cell, T)>,
    /// The items' cells in the order given (used while rebuilding).
    cells: Vec<Cell>,
}

/// Cell coordinates. i32 keeps the entries compact; coordinates beyond its range saturate,
/// which only merges far-away cells (the caller checks distances anyway).
type Cell = (i32, i32);

/// ⌊q⌋, saturating. `f64::floor` is a libm call on baseline x86-64 (no SSE4.1), and this is
/// on the hot path of every rebuild and query.
fn floor_i32(q: f64) -> i32 {
    let t = q as i32; // truncates toward zero, saturates, NaN → 0
    if f64::from(t) > q {
        t.saturating_sub(1)
    } else {
        t
    }
}

impl<T: Copy> NeighbourGrid<T> {
    /// An empty grid for finding items within `range` (m) of a point; non-positive or
    /// non-finite ranges are replaced by 1 m.
    pub fn new(range: f64) -> Self {
        let range = if range.is_finite() && range > 0.0 {
            range
        } else {
            1.0
        };
        Self {
            // A hair wider than the range, so rounding in x / cell never puts an item at
            // exactly `range` two cells away (exact for coordinates within 10⁶ cells).
            inv_cell: 1.0 / (range * (1.0 + 1e-9)),
            mask: 0,
            dense: None,
            start: Vec::new(),
            sorted: Vec::new(),
            cells: Vec::new(),
        }
    }

    fn cell_of(&self, p: &Vec2) -> Cell {
        (
            floor_i32(p.x * self.inv_cell),
            floor_i32(p.y * self.inv_cell),
        )
    }

    fn bucket(&self, (cx, cy): Cell) -> usize {
        let (cx, cy) = (i64::from(cx), i64::from(cy));
        if let Some((x0, y0, w, _)) = self.dense {
            ((cy - y0) * w + (cx - x0)) as usize
        } else {
            // Teschner et al.'s spatial hash primes.
            let h = (cx.wrapping_mul(73_856_093) ^ cy.wrapping_mul(19_349_663)) as u64;
            (h as usize) & self.mask
        }
    }

    /// Re-indexes the grid for `items`, each at `position(item)` (m). O(N + buckets). The
    /// items are iterated twice (cells, then placement), so nothing is staged in between.
    ///
    /// # Panics
    /// With 2³² items or more (the buckets count in 32 bits).
    pub fn rebuild<I>(&mut self, items: I, position: impl Fn(&T) -> Vec2)
    where
        I: Iterator<Item = T> + Clone,
    {
        self.cells.clear();
        let (mut lo, mut hi) = ((i32::MAX, i32::MAX), (i32::MIN, i32::MIN));
        let mut first = None;
        for item in items.clone() {
            let c = self.cell_of(&position(&item));
            lo = (lo.0.min(c.0), lo.1.min(c.1));
            hi = (hi.0.max(c.0), hi.1.max(c.1));
            self.cells.push(c);
            first.get_or_insert((c, item));
        }
        let n = self.cells.len();
        assert!(
            u32::try_from(n).is_ok(),
            "a grid holds fewer than 2^32 items"
        );
        let (w, h) = (
            i64::from(hi.0) - i64::from(lo.0) + 1,
            i64::from(hi.1) - i64::from(lo.1) + 1,
        );
        // Dense when the occupied region has at most 16N + 64 cells.
        let most = i64::try_from(n)
            .unwrap_or(i64::MAX / 32)
            .saturating_mul(16)
            .saturating_add(64);
        let dense_cells = w.checked_mul(h).filter(|&c| n > 0 && c <= most);
        self.dense = dense_cells.map(|_| (i64::from(lo.0), i64::from(lo.1), w, h));
        let buckets =
            dense_cells.map_or_else(|| (2 * n).next_power_of_two().max(16), |c| c as usize);
        self.mask = buckets.next_power_of_two() - 1;
        // Counting sort. Counts go two slots up and are summed (in a register: summing in
        // place would chain every cell through a store and a load), so `start[b + 1]` is
        // where bucket b begins; placing the items advances it to where b ends, which is
        // where b + 1 begins. Each bucket keeps the order given.
        self.start.clear();
        self.start.resize(buckets + 2, 0);
        for k in 0..n {
            let b = self.bucket(self.cells[k]);
            self.start[b + 2] += 1;
        }
        let mut end = 0;
        for s in &mut self.start {
            end += *s;
            *s = end;
        }
        // Every slot is overwritten below; only a change of size writes placeholders.
        self.sorted.truncate(n);
        if let Some(filler) = first {
            self.sorted.resize(n, filler);
        }
        for (k, item) in items.enumerate() {
            let c = self.cells[k];
            let b = self.bucket(c);
            self.sorted[self.start[b + 1] as usize] = (c, item);
            self.start[b + 1] += 1;
        }
    }

    /// The indexed items in grid order (cell by cell): visiting them in this order makes
    /// consecutive queries touch neighbouring cells.
    pub fn items(&self) -> impl ExactSizeIterator<Item = &T> {
        self.sorted.iter().map(|(_, item)| item)
    }

    /// The `k`-th item in grid order.
    ///
    /// # Panics
    /// If `k` is not below [`Self::len`].
    pub fn item(&self, k: usize) -> &T {
        &self.sorted[k].1
    }

    /// The number of indexed items.
    pub fn len(&self) -> usize {
        self.sorted.len()
    }

    /// Whether no item is indexed.
    pub fn is_empty(&self) -> bool {
        self.sorted.is_empty()
    }

    /// Calls `visit` once for every indexed item whose cell is within one cell of `p`'s — a
    /// superset of the items within the grid's range of `p` (the caller checks the
    /// distance). The order is unspecified.
    pub fn for_each_candidate(&self, p: &Vec2, visit: impl FnMut(&T)) {
        if !self.sorted.is_empty() {
            self.for_each_in_block(self.cell_of(p), visit);
        }
    }

    /// [`Self::for_each_candidate`] around the `k`-th item in grid order (as [`Self::items`]
    /// yields them), the item itself included; its cell is already known.
    ///
    /// # Panics
    /// If `k` is not below [`Self::len`].
    pub fn for_each_candidate_of(&self, k: usize, visit: impl FnMut(&T)) {
        self.for_each_in_block(self.sorted[k].0, visit);
    }

    /// Visits the items of the 3 × 3 block of cells centred on `(cx, cy)`.
    fn for_each_in_block(&self, (cx, cy): Cell, mut visit: impl FnMut(&T)) {
        if let Some((x0, y0, w, h)) = self.dense {
            let (cx, cy) = (i64::from(cx), i64::from(cy));
            // Each row of the 3 × 3 block is one contiguous run of cells, hence of items.
            let (xa, xb) = ((cx - 1).max(x0), (cx + 1).min(x0 + w - 1));
            if xa > xb {
                return;
            }
            for y in (cy - 1).max(y0)..=(cy + 1).min(y0 + h - 1) {
                let row = (y - y0) * w - x0;
                let (a, b) = ((row + xa) as usize, (row + xb) as usize);
                for (_, item) in &self.sorted[self.start[a] as usize..self.start[b + 1] as usize] {
                    visit(item);
                }
            }
            return;
        }
        let mut seen = [usize::MAX; 9];
        let mut k = 0;
        for dx in -1..=1 {
            for dy in -1..=1 {
                let b = self.bucket((cx.wrapping_add(dx), cy.wrapping_add(dy)));
                if seen[..k].contains(&b) {
                    continue;
                }
                seen[k] = b;
                k += 1;
                let run = self.start[b] as usize..self.start[b + 1] as usize;
                for ((jx, jy), item) in &self.sorted[run] {
                    let near = |a: i32, b: i32| (i64::from(a) - i64::from(b)).abs() <= 1;
                    if near(*jx, cx) && near(*jy, cy) {
                        visit(item);
                    }
                }
            }
        }
    }
}

/// The pairs of items within a range of each other, kept from step to step while the items
/// move little (a Verlet list). Built from a [`NeighbourGrid`] with a margin, the `skin`, it
/// holds every pair within `range + skin` at the build, which includes every pair within
/// `range` for as long as no item has moved more than `skin / 2` since (the triangle
/// inequality); it is rebuilt once one has. Between builds a step checks each item's
/// displacement and the listed pairs' distances: no grid, no cells.
#[derive(Debug, Clone)]
pub struct PairList {
    /// range + skin, a hair wider so rounding cannot drop a pair at exactly it (m).
    reach: f64,
    /// (skin / 2)² (m²).
    drift_sq: f64,
    grid: NeighbourGrid<(usize, Vec2)>,
    /// Where each item was at the last build.
    anchors: Vec<Vec2>,
    /// Every pair (a, b), a < b, of item positions within `reach` at the last build, sorted.
    pairs: Vec<(usize, usize)>,
    builds: u64,
}

impl PairList {
    /// A list for pairs within `range` (m), built with a margin of `skin` (m); a skin that
    /// is not positive and finite counts as 0, which rebuilds whenever an item moves.
    pub fn new(range: f64, skin: f64) -> Self {
        let skin = if skin.is_finite() && skin > 0.0 {
            skin
        } else {
            0.0
        };
        let reach = (range + skin) * (1.0 + 1e-9);
        Self {
            reach,
            drift_sq: 0.25 * skin * skin,
            grid: NeighbourGrid::new(reach),
            anchors: Vec::new(),
            pairs: Vec::new(),
            builds: 0,
        }
    }

    /// The list with room for `pairs` pairs, so that builds up to that many allocate none.
    #[must_use]
    pub fn with_room(mut self, pairs: usize) -> Self {
        self.pairs.reserve(pairs);
        self
    }

    /// Brings the list up to date for items at `positions` (m), the same items in the same
    /// order at every call: rebuilt when their number changed or one has moved more than
    /// skin / 2 (or to NaN) since the last build. Whether it was rebuilt.
    pub fn update<I>(&mut self, positions: I) -> bool
    where
        I: ExactSizeIterator<Item = Vec2> + Clone,
    {
        let drift_sq = self.drift_sq;
        // A NaN position is not within and forces a build.
        let stayed = |(a, p): (&Vec2, Vec2)| (p - a).norm_squared() <= drift_sq;
        if self.builds > 0
            && self.anchors.len() == positions.len()
            && self.anchors.iter().zip(positions.clone()).all(stayed)
        {
            return false;
        }
        self.anchors.clear();
        self.anchors.extend(positions.clone());
        self.grid.rebuild(positions.enumerate(), |&(_, p)| p);
        self.pairs.clear();
        let (grid, pairs, reach_sq) = (&self.grid, &mut self.pairs, self.reach * self.reach);
        for k in 0..grid.len() {
            let (a, p) = *grid.item(k);
            grid.for_each_candidate_of(k, |&(b, q)| {
                if a < b && (q - p).norm_squared() <= reach_sq {
                    pairs.push((a, b));
                }
            });
        }
        self.pairs.sort_unstable();
        self.builds += 1;
        true
    }

    /// Every pair (a, b), a < b, of item positions (their places in the order given to
    /// [`Self::update`]) that may be within the range now, sorted: a superset of those that
    /// are (the caller checks the distance).
    pub fn candidates(&self) -> &[(usize, usize)] {
        &self.pairs
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use petrel_core::rng::SplitMix64;

    #[test]
    fn floor_matches_the_library_floor_and_saturates() {
        for q in [
            -2.5,
            -2.0,
            -1e-300,
            -0.0,
            0.0,
            0.3,
            1.0,
            1.999_999_999,
            7e8,
            -7e8,
        ] {
            assert_eq!(i64::from(floor_i32(q)), q.floor() as i64, "q = {q}");
        }
        assert_eq!(floor_i32(1e30), i32::MAX);
        assert_eq!(floor_i32(-1e30), i32::MIN);
        assert_eq!(floor_i32(f64::NAN), 0);
    }

    #[test]
    fn a_vessel_at_exactly_the_range_is_a_candidate() {
        // A vessel just left of a cell edge is in cell −1, one exactly `range` to its right in
        // cell 1 if the cell is exactly `range` wide: two cells apart, out of the 3 × 3 block.
        for range in [0.1, 0.3, 1.7, 2.0, 3.0, 250.0] {
            let a = Vec2::new(-1e-300, 0.0);
            let b = Vec2::new(range, 0.0);
            assert!((b - a).norm_squared() <= range * range);
            let mut grid = NeighbourGrid::new(range);
            grid.rebuild([(0, a), (1, b)].into_iter(), |&(_, p)| p);
            let mut found = false;
            grid.for_each_candidate(&a, |&(j, _)| found |= j == 1);
            assert!(found, "range {range}");
        }
    }

    #[test]
    fn work_per_query_does_not_grow_with_the_fleet() {
        // One vessel per 36 m² (the generator's random layout) and a 2 m range: a query
        // visits the 3 × 3 block of 2 m cells, 36 m², so itself and one other on average —
        // for any fleet size. An all-pairs search would visit N.
        let mut rng = SplitMix64::new(5);
        for n in [1000usize, 4000, 16000] {
            let side = 6.0 * (n as f64).sqrt();
            let pts: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.uniform(0.0, side), rng.uniform(0.0, side)))
                .collect();
            let mut grid = NeighbourGrid::new(2.0);
            grid.rebuild(0..n, |&j| pts[j]);
            let mut visited = 0usize;
            for k in 0..n {
                grid.for_each_candidate_of(k, |_| visited += 1);
            }
            let per_query = visited as f64 / n as f64;
            assert!(
                (per_query - 2.0).abs() < 0.2,
                "n = {n}: {per_query} per query"
            );
        }
    }

    #[test]
    fn finds_exactly_the_vessels_in_range_once_each() {
        let mut rng = SplitMix64::new(3);
        for n in [0usize, 1, 7, 200, 1500] {
            let pts: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(rng.uniform(-30.0, 30.0), rng.uniform(-30.0, 30.0)))
                .collect();
            let mut grid = NeighbourGrid::new(2.0);
            grid.rebuild(0..n, |&j| pts[j]);
            for (i, p) in pts.iter().enumerate().take(100) {
                let mut found = Vec::new();
                grid.for_each_candidate(p, |&j| {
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
            // Grid order is a permutation, and a query by grid position sees the same
            // candidates as one by the item's own position.
            let mut order: Vec<usize> = grid.items().copied().collect();
            order.sort_unstable();
            assert_eq!(order, (0..n).collect::<Vec<_>>());
            for k in (0..n).step_by(7) {
                let (mut by_rank, mut by_point) = (Vec::new(), Vec::new());
                grid.for_each_candidate_of(k, |&j| by_rank.push(j));
                grid.for_each_candidate(&pts[*grid.item(k)], |&j| by_point.push(j));
                assert_eq!(by_rank, by_point, "n = {n}, rank {k}");
            }
        }
    }

    #[test]
    fn a_pair_list_holds_every_pair_in_range_while_its_items_wander() {
        // Points on a random walk, some fast: at every step the listed candidates within
        // range are exactly the brute force's pairs, and the list is rebuilt now and then,
        // not at every step.
        let (range, skin) = (2.0, 0.5);
        let mut rng = SplitMix64::new(9);
        let n = 400;
        let mut pts: Vec<Vec2> = (0..n)
            .map(|_| Vec2::new(rng.uniform(0.0, 120.0), rng.uniform(0.0, 120.0)))
            .collect();
        let mut list = PairList::new(range, skin);
        let steps = 300;
        for step in 0..steps {
            list.update(pts.iter().copied());
            let found: Vec<(usize, usize)> = (list.candidates().iter().copied())
                .filter(|&(a, b)| (pts[b] - pts[a]).norm() <= range)
                .collect();
            let brute: Vec<(usize, usize)> = (0..n)
                .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
                .filter(|&(a, b)| (pts[b] - pts[a]).norm() <= range)
                .collect();
            assert_eq!(found, brute, "step {step}");
            for (k, p) in pts.iter_mut().enumerate() {
                let speed = if k % 10 == 0 { 0.06 } else { 0.01 };
                *p += Vec2::new(rng.uniform(-speed, speed), rng.uniform(-speed, speed));
            }
        }
        let builds = list.builds();
        assert!(builds > 10 && builds < steps / 2, "{builds} builds");
    }
}
