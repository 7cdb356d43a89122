//! Uniform neighbour grid: the occupied cells (edge = the search radius), each with the
//! run of its points, ascending, built with a counting sort, so building is O(N) and a
//! query looks at the 27 cells around a point. A compact cloud (its box of cells at most
//! [`DENSE_CELLS_PER_POINT`] cells per point, as a formation's) numbers every cell of its
//! box, z fastest, so the three cells of a z-column are one run of points and a query
//! reads 9 runs; a sparse one keeps its occupied cells in an open-addressing table. Either
//! way a query visits the cells in the same fixed order and each cell's points in
//! ascending index, so the visiting order — and every sum built from it — is
//! deterministic and does not depend on the layout (tested).

use crate::math::Vec3;

/// A uniform grid over a point cloud.
#[derive(Debug, Clone, Default)]
pub struct NeighbourGrid {
    cell: f64,
    /// table size − 1 (a power of two minus one)
    mask: usize,
    /// log2 of the table size, for the multiplicative hash
    bits: u32,
    /// open-addressing table of the occupied cells (linear probing, load ≤ 1/2)
    slots: Vec<Slot>,
    /// the points, cell by cell, ascending within a cell; a slot's run indexes it
    members: Vec<u32>,
    /// cell of each point (by point index)
    cells: Vec<[i64; 3]>,
    /// slot of each point's cell (by point index; unused for non-finite points)
    slot_of: Vec<u32>,
    /// the smallest and largest occupied cell index per axis: a query skips the cells
    /// outside (a flat formation looks up 9 of its 27 cells, not 27)
    lo: [i64; 3],
    hi: [i64; 3],
    /// the dense layout: `runs[c]..runs[c + 1]` are the points of box cell c (numbered
    /// x-major, z fastest) in `members`; empty when the table is used
    runs: Vec<u32>,
    /// the box's cells along y and z
    extent: [i64; 2],
}

/// A cloud whose box of cells has at most this many cells per point (and at most 2²⁸) is
/// laid out densely.
pub const DENSE_CELLS_PER_POINT: usize = 4;

/// One occupied cell: its key and its points `members[start..end]`. An empty slot has
/// `key[0] == EMPTY`.
#[derive(Debug, Clone, Copy)]
struct Slot {
    key: [i64; 3],
    start: u32,
    end: u32,
}

/// The key of an empty slot and the cell of a non-finite point: below every clamped
/// cell index (|index| ≤ `MAX_CELL` + 1).
const EMPTY: i64 = i64::MIN;

const FREE: Slot = Slot {
    key: [EMPTY; 3],
    start: 0,
    end: 0,
};

/// The hash multipliers of the three axes.
const PRIMES: [i64; 3] = [73_856_093, 19_349_663, 83_492_791];

/// The hash terms of cells c − 1, c, c + 1 along one axis: a cell's hash mixes the xor of
/// its three axes' terms, so a query multiplies 9 times instead of 81.
fn axis_terms(c: i64, prime: i64) -> [i64; 3] {
    [-1, 0, 1].map(|d| (c + d).wrapping_mul(prime))
}

/// The 13 cell offsets after (0, 0, 0) in lexicographic (dx, dy, dz) order: with the own
/// cell's higher indices, one half of the 27-cell neighbourhood, so every pair is found
/// from exactly one of its two points.
const FORWARD: [[i64; 3]; 13] = [
    [0, 0, 1],
    [0, 1, -1],
    [0, 1, 0],
    [0, 1, 1],
    [1, -1, -1],
    [1, -1, 0],
    [1, -1, 1],
    [1, 0, -1],
    [1, 0, 0],
    [1, 0, 1],
    [1, 1, -1],
    [1, 1, 0],
    [1, 1, 1],
];

impl NeighbourGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// The home slot of a cell whose axis terms xor to `h` (Fibonacci hashing: the top
    /// bits of h × 2⁶⁴/φ, so lattice-regular cells spread over the table).
    #[inline(always)]
    fn home(&self, h: i64) -> usize {
        ((h as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) >> (64 - self.bits)) as usize
    }

    fn home_of(&self, c: &[i64; 3]) -> usize {
        self.home(
            c[0].wrapping_mul(PRIMES[0])
                ^ c[1].wrapping_mul(PRIMES[1])
                ^ c[2].wrapping_mul(PRIMES[2]),
        )
    }

    /// The slot holding cell `q`, probing from `home`; `None` if no point is in it.
    #[inline(always)]
    fn find(&self, home: usize, q: &[i64; 3]) -> Option<&Slot> {
        let mut s = home;
        loop {
            let slot = &self.slots[s];
            if slot.key == *q {
                return Some(slot);
            }
            if slot.key[0] == EMPTY {
                return None;
            }
            s = (s + 1) & self.mask;
        }
    }

    /// Rebuilds the grid over `points` with cell edge `cell` (the search radius).
    /// Non-finite points are left out.
    pub fn build(&mut self, points: &[Vec3], cell: f64) {
        self.build_layout(points, cell, true);
    }

    /// [`Self::build`], the dense layout only if `dense_allowed` (tests compare the two).
    fn build_layout(&mut self, points: &[Vec3], cell: f64, dense_allowed: bool) {
        let n = points.len();
        self.cell = cell;
        let size = (2 * n).next_power_of_two().max(16);
        self.mask = size - 1;
        self.bits = size.trailing_zeros();
        self.cells.clear();
        self.cells.extend(points.iter().map(|p| {
            if p.iter().all(|x| x.is_finite()) {
                [
                    cell_index(p.x, cell),
                    cell_index(p.y, cell),
                    cell_index(p.z, cell),
                ]
            } else {
                [EMPTY; 3]
            }
        }));
        (self.lo, self.hi) = ([i64::MAX; 3], [i64::MIN; 3]);
        for c in self.cells.iter().filter(|c| c[0] != EMPTY) {
            for ((lo, hi), &x) in self.lo.iter_mut().zip(&mut self.hi).zip(c) {
                (*lo, *hi) = ((*lo).min(x), (*hi).max(x));
            }
        }
        self.runs.clear();
        if let Some(cells) = self.dense_cells(n).filter(|_| dense_allowed) {
            self.build_dense(cells);
            return;
        }
        self.slots.clear();
        self.slots.resize(size, FREE);
        self.slot_of.clear();
        self.slot_of.resize(n, 0);
        // insert each point's cell, counting its points in `end`
        for (i, c) in self.cells.iter().enumerate() {
            if c[0] == EMPTY {
                continue;
            }
            let mut s = self.home_of(c);
            while self.slots[s].key != *c && self.slots[s].key[0] != EMPTY {
                s = (s + 1) & self.mask;
            }
            let slot = &mut self.slots[s];
            slot.key = *c;
            slot.end += 1;
            self.slot_of[i] = s as u32;
        }
        // runs in slot order, then the points in index order (ascending within a cell)
        let mut next = 0;
        for slot in &mut self.slots {
            let count = slot.end;
            slot.start = next;
            slot.end = next;
            next += count;
        }
        self.members.clear();
        self.members.resize(next as usize, 0);
        for (i, c) in self.cells.iter().enumerate() {
            if c[0] != EMPTY {
                let slot = &mut self.slots[self.slot_of[i] as usize];
                self.members[slot.end as usize] = i as u32;
                slot.end += 1;
            }
        }
    }

    /// The number of cells of the occupied box if `n` points are laid out densely.
    fn dense_cells(&self, n: usize) -> Option<usize> {
        if self.lo[0] > self.hi[0] {
            return None; // no finite point
        }
        let side = |a: usize| usize::try_from(self.hi[a] - self.lo[a] + 1).ok();
        let cells = side(0)?.checked_mul(side(1)?)?.checked_mul(side(2)?)?;
        (cells <= DENSE_CELLS_PER_POINT * n.max(16) && cells < 1 << 28).then_some(cells)
    }

    /// The box-cell number of cell `c` (inside the box).
    #[inline(always)]
    fn box_index(&self, c: [i64; 3]) -> usize {
        let [ey, ez] = self.extent;
        (((c[0] - self.lo[0]) * ey + (c[1] - self.lo[1])) * ez + (c[2] - self.lo[2])) as usize
    }

    /// The dense layout over `cells` box cells: a counting sort of the points by box cell.
    fn build_dense(&mut self, cells: usize) {
        self.extent = [self.hi[1] - self.lo[1] + 1, self.hi[2] - self.lo[2] + 1];
        self.slots.clear();
        let mut runs = std::mem::take(&mut self.runs);
        runs.resize(cells + 1, 0);
        for c in self.cells.iter().filter(|c| c[0] != EMPTY) {
            runs[self.box_index(*c) + 1] += 1;
        }
        for k in 1..runs.len() {
            runs[k] += runs[k - 1];
        }
        self.members.clear();
        self.members.resize(runs[cells] as usize, 0);
        // each cell's points in index order; `runs[c]` advances to the cell's end, then
        // the ends shift back into starts
        for (i, c) in self.cells.iter().enumerate() {
            if c[0] != EMPTY {
                let k = self.box_index(*c);
                self.members[runs[k] as usize] = i as u32;
                runs[k] += 1;
            }
        }
        runs.copy_within(0..cells, 1);
        runs[0] = 0;
        self.runs = runs;
    }

    /// Dense layout: the points of box cells `from..=to` (consecutive), with index ≥
    /// `start`, as [`Self::visit`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn visit_run(
        &self,
        (from, to): (usize, usize),
        points: &[Vec3],
        p: &Vec3,
        r2: f64,
        i: usize,
        start: usize,
        f: &mut impl FnMut(usize),
    ) {
        let run = &self.members[self.runs[from] as usize..self.runs[to + 1] as usize];
        visit_members(run, points, p, r2, i, start, f);
    }

    /// Calls `f(j)` for every point j ≠ `i` with ‖p_j − p_i‖ < cell edge: the 27 cells
    /// around p_i in lexicographic (dx, dy, dz) order, ascending j within a cell.
    pub fn for_each_neighbour(&self, points: &[Vec3], i: usize, mut f: impl FnMut(usize)) {
        let c = self.cells[i];
        if c[0] == EMPTY {
            return;
        }
        if !self.runs.is_empty() {
            let (p, r2) = (points[i], self.cell * self.cell);
            let (z0, z1) = ((c[2] - 1).max(self.lo[2]), (c[2] + 1).min(self.hi[2]));
            for x in (c[0] - 1).max(self.lo[0])..=(c[0] + 1).min(self.hi[0]) {
                for y in (c[1] - 1).max(self.lo[1])..=(c[1] + 1).min(self.hi[1]) {
                    let cells = (self.box_index([x, y, z0]), self.box_index([x, y, z1]));
                    self.visit_run(cells, points, &p, r2, i, 0, &mut f);
                }
            }
            return;
        }
        let (hx, hy, hz) = (
            axis_terms(c[0], PRIMES[0]),
            axis_terms(c[1], PRIMES[1]),
            axis_terms(c[2], PRIMES[2]),
        );
        let (p, r2) = (points[i], self.cell * self.cell);
        let inside = |a: usize, v: i64| self.lo[a] <= v && v <= self.hi[a];
        for (x, hx) in (c[0] - 1..).zip(hx).filter(|(x, _)| inside(0, *x)) {
            for (y, hy) in (c[1] - 1..).zip(hy).filter(|(y, _)| inside(1, *y)) {
                let hxy = hx ^ hy;
                for (z, hz) in (c[2] - 1..).zip(hz).filter(|(z, _)| inside(2, *z)) {
                    let q = [x, y, z];
                    if let Some(slot) = self.find(self.home(hxy ^ hz), &q) {
                        self.visit(slot, points, &p, r2, i, 0, &mut f);
                    }
                }
            }
        }
    }

    /// Calls `f(j)` for the neighbours j of `i` (as [`Self::for_each_neighbour`]) in the
    /// 13 cells after i's own (lexicographic offsets) and, in i's own cell, those with
    /// j > i. Over all i this visits every neighbour pair exactly once: the relation is
    /// symmetric (cells differ by at most one per axis, exact distance test), and of the
    /// offsets d and −d between two cells exactly one is in the forward half.
    pub fn for_each_pair_from(&self, points: &[Vec3], i: usize, mut f: impl FnMut(usize)) {
        let c = self.cells[i];
        if c[0] == EMPTY {
            return;
        }
        let (p, r2) = (points[i], self.cell * self.cell);
        let dense = !self.runs.is_empty();
        if dense {
            let k = self.box_index(c);
            self.visit_run((k, k), points, &p, r2, i, i + 1, &mut f);
        } else {
            let own = &self.slots[self.slot_of[i] as usize];
            self.visit(own, points, &p, r2, i, i + 1, &mut f);
        }
        for d in &FORWARD {
            let q = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            if (0..3).any(|a| q[a] < self.lo[a] || q[a] > self.hi[a]) {
                continue;
            }
            if dense {
                let k = self.box_index(q);
                self.visit_run((k, k), points, &p, r2, i, 0, &mut f);
            } else if let Some(slot) = self.find(self.home_of(&q), &q) {
                self.visit(slot, points, &p, r2, i, 0, &mut f);
            }
        }
    }

    /// The points of one cell other than `i`, with index ≥ `from`, closer to `p` = p_i
    /// than the cell edge (r2 = its square), in ascending index.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn visit(
        &self,
        slot: &Slot,
        points: &[Vec3],
        p: &Vec3,
        r2: f64,
        i: usize,
        from: usize,
        f: &mut impl FnMut(usize),
    ) {
        let run = &self.members[slot.start as usize..slot.end as usize];
        visit_members(run, points, p, r2, i, from, f);
    }
}

/// The points of `run` other than `i`, with index ≥ `from`, closer to `p` = p_i than
/// √`r2`, in the run's order.
#[inline(always)]
fn visit_members(
    run: &[u32],
    points: &[Vec3],
    p: &Vec3,
    r2: f64,
    i: usize,
    from: usize,
    f: &mut impl FnMut(usize),
) {
    for &j in run {
        let j = j as usize;
        if j != i && j >= from && (points[j] - p).norm_squared() < r2 {
            f(j);
        }
    }
}

/// Largest cell index magnitude: 2⁵² keeps every index ± 1 exact and far from the
/// sentinel `i64::MIN`, so points beyond it (|x| > 2⁵² cells) share the edge cells instead
/// of overflowing. Neighbours are still found: the exact distance test decides, and the
/// clamp keeps the order of cells, so two points within one cell edge stay within one cell.
const MAX_CELL: f64 = 4_503_599_627_370_496.0;

/// The grid cell of coordinate `x` for cell edge `cell`, saturated at ±`MAX_CELL`.
pub(super) fn cell_index(x: f64, cell: f64) -> i64 {
    (x / cell).floor().clamp(-MAX_CELL, MAX_CELL) as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn far_points_keep_their_neighbours_and_do_not_overflow() {
        // at ±1e20 m the cell index saturates instead of overflowing (a debug panic, a wrap
        // in release) or hitting the "not finite" sentinel (neighbours silently lost)
        for base in [1e20, -1e20, 1e300, -1e300] {
            let pts = vec![
                Vec3::new(base, 0.0, 0.0),
                Vec3::new(base, 0.0, 0.0),
                Vec3::new(0.0, 0.0, 0.0),
            ];
            let mut g = NeighbourGrid::new();
            g.build(&pts, 5.0);
            let mut found = Vec::new();
            g.for_each_neighbour(&pts, 0, |j| found.push(j));
            assert_eq!(found, vec![1], "base {base}");
            let mut none = Vec::new();
            g.for_each_neighbour(&pts, 2, |j| none.push(j));
            assert!(none.is_empty());
        }
        assert_eq!(cell_index(-0.5, 1.0), -1);
        assert_eq!(cell_index(1e300, 1.0), MAX_CELL as i64);
    }
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn grid_matches_brute_force(
            pts in proptest::collection::vec((-20.0f64..20.0, -20.0f64..20.0, -5.0f64..5.0), 1..300),
            radius in 0.5f64..6.0,
        ) {
            let points: Vec<Vec3> = pts.iter().map(|&(x, y, z)| Vec3::new(x, y, z)).collect();
            let mut g = NeighbourGrid::new();
            g.build(&points, radius);
            // the table layout visits the same points in the same order
            let mut table = NeighbourGrid::new();
            table.build_layout(&points, radius, false);
            prop_assert!(table.runs.is_empty());
            let mut pairs = Vec::new();
            for i in 0..points.len() {
                let mut got = Vec::new();
                g.for_each_neighbour(&points, i, |j| got.push(j));
                let mut from_table = Vec::new();
                table.for_each_neighbour(&points, i, |j| from_table.push(j));
                prop_assert_eq!(&got, &from_table);
                let (mut a, mut b) = (Vec::new(), Vec::new());
                g.for_each_pair_from(&points, i, |j| a.push(j));
                table.for_each_pair_from(&points, i, |j| b.push(j));
                prop_assert_eq!(a, b);
                // the visiting order the planner's sums depend on: by cell offset
                // (lexicographic), then ascending index
                let cell = |k: usize| points[k].map(|x| cell_index(x, radius));
                let mut want: Vec<usize> = (0..points.len())
                    .filter(|&j| j != i && (points[j] - points[i]).norm_squared() < radius * radius)
                    .collect();
                want.sort_by_key(|&j| ((cell(j) - cell(i)).as_slice().to_vec(), j));
                prop_assert_eq!(&got, &want);
                g.for_each_pair_from(&points, i, |j| pairs.push((i.min(j), i.max(j))));
            }
            // every neighbour pair exactly once
            let mut all: Vec<(usize, usize)> = (0..points.len())
                .flat_map(|i| (i + 1..points.len()).map(move |j| (i, j)))
                .filter(|&(i, j)| (points[j] - points[i]).norm_squared() < radius * radius)
                .collect();
            pairs.sort_unstable();
            all.sort_unstable();
            prop_assert_eq!(pairs, all);
        }
    }

    #[test]
    fn dense_and_table_layouts_visit_the_same_points_in_the_same_order() {
        // a jittered 3-D lattice inside the repulsion range (a formation: dense) and the
        // same with a far outlier (its box is sparse: the table)
        let mut points: Vec<Vec3> = (0..1000)
            .map(|k| {
                let (a, b, c) = ((k % 10) as f64, ((k / 10) % 10) as f64, (k / 100) as f64);
                let jitter = ((k * 7919) % 13) as f64 * 0.1;
                Vec3::new(4.5 * a + jitter, 4.5 * b - jitter, 4.5 * c)
            })
            .collect();
        for outlier in [false, true] {
            if outlier {
                points.push(Vec3::new(1e4, 0.0, 0.0));
            }
            let (mut g, mut table) = (NeighbourGrid::new(), NeighbourGrid::new());
            g.build(&points, 5.0);
            table.build_layout(&points, 5.0, false);
            assert_eq!(g.runs.is_empty(), outlier, "layout");
            let mut found = 0;
            for i in 0..points.len() {
                let (mut a, mut b, mut c, mut d) = (vec![], vec![], vec![], vec![]);
                g.for_each_neighbour(&points, i, |j| a.push(j));
                table.for_each_neighbour(&points, i, |j| b.push(j));
                g.for_each_pair_from(&points, i, |j| c.push(j));
                table.for_each_pair_from(&points, i, |j| d.push(j));
                assert_eq!((&a, &c), (&b, &d), "point {i}");
                found += a.len();
            }
            assert!(found > 4000, "{found} neighbours");
        }
    }

    #[test]
    fn non_finite_points_are_skipped() {
        let pts = vec![
            Vec3::zeros(),
            Vec3::new(f64::NAN, 0.0, 0.0),
            Vec3::new(0.5, 0.0, 0.0),
        ];
        let mut g = NeighbourGrid::new();
        g.build(&pts, 1.0);
        let mut got = Vec::new();
        g.for_each_neighbour(&pts, 0, |j| got.push(j));
        assert_eq!(got, vec![2]);
    }
}
