//! Uniform neighbour grid: the occupied cells (edge = the search radius) are kept in an
//! open-addressing table, each with the run of its points, ascending, built with a
//! counting sort, so building is O(N) and a query looks up the 27 cells around a point.
//! A query visits the cells in a fixed order and each cell's points in ascending index,
//! so the visiting order — and every sum built from it — is deterministic.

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
}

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

    /// Calls `f(j)` for every point j ≠ `i` with ‖p_j − p_i‖ < cell edge: the 27 cells
    /// around p_i in lexicographic (dx, dy, dz) order, ascending j within a cell.
    pub fn for_each_neighbour(&self, points: &[Vec3], i: usize, mut f: impl FnMut(usize)) {
        let c = self.cells[i];
        if c[0] == EMPTY {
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
        let own = &self.slots[self.slot_of[i] as usize];
        self.visit(own, points, &p, r2, i, i + 1, &mut f);
        for d in &FORWARD {
            let q = [c[0] + d[0], c[1] + d[1], c[2] + d[2]];
            if (0..3).any(|a| q[a] < self.lo[a] || q[a] > self.hi[a]) {
                continue;
            }
            if let Some(slot) = self.find(self.home_of(&q), &q) {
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
        for &j in &self.members[slot.start as usize..slot.end as usize] {
            let j = j as usize;
            if j != i && j >= from && (points[j] - p).norm_squared() < r2 {
                f(j);
            }
        }
    }
}

/// Largest cell index magnitude: 2⁵² keeps every index ± 1 exact and far from the
/// sentinel `i64::MIN`, so points beyond it (|x| > 2⁵² cells) share the edge cells instead
/// of overflowing. Neighbours are still found: the exact distance test decides, and the
/// clamp keeps the order of cells, so two points within one cell edge stay within one cell.
const MAX_CELL: f64 = 4_503_599_627_370_496.0;

/// The grid cell of coordinate `x` for cell edge `cell`, saturated at ±`MAX_CELL`.
fn cell_index(x: f64, cell: f64) -> i64 {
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
            let mut pairs = Vec::new();
            for i in 0..points.len() {
                let mut got = Vec::new();
                g.for_each_neighbour(&points, i, |j| got.push(j));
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

/// A static index of spheres for "which spheres can influence this point": each sphere
/// of influence radius r_k (obstacle radius + repulsion range) is listed in every cell
/// it overlaps. A query returns one cell's list, in ascending obstacle index, so sums
/// over it equal a linear scan's bit for bit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SphereIndex {
    cell: f64,
    /// FxHash: looked up by every agent at every step, where SipHash cost 5 % of a swarm
    /// step (perf); only looked up, never iterated, so the hasher cannot change a result
    cells: rustc_hash::FxHashMap<[i64; 3], Vec<u32>>,
}

impl SphereIndex {
    /// Indexes spheres (`centre`, influence radius). The cell edge is the largest
    /// influence diameter, so the largest sphere spans at most 2 × 2 × 2 cells.
    pub fn new(spheres: &[(Vec3, f64)]) -> Self {
        let cell = spheres
            .iter()
            .map(|s| 2.0 * s.1)
            .fold(0.0f64, f64::max)
            .max(1e-9);
        let mut cells = rustc_hash::FxHashMap::<[i64; 3], Vec<u32>>::default();
        for (k, (c, r)) in spheres.iter().enumerate() {
            let lo = (c - Vec3::repeat(*r)) / cell;
            let hi = (c + Vec3::repeat(*r)) / cell;
            for i in lo.x.floor() as i64..=hi.x.floor() as i64 {
                for j in lo.y.floor() as i64..=hi.y.floor() as i64 {
                    for l in lo.z.floor() as i64..=hi.z.floor() as i64 {
                        cells.entry([i, j, l]).or_default().push(k as u32);
                    }
                }
            }
        }
        Self { cell, cells }
    }

    /// The spheres whose influence may reach `p` (a superset), ascending.
    pub fn candidates(&self, p: &Vec3) -> &[u32] {
        if !p.iter().all(|x| x.is_finite()) {
            return &[];
        }
        let key = [
            cell_index(p.x, self.cell),
            cell_index(p.y, self.cell),
            cell_index(p.z, self.cell),
        ];
        self.cells.get(&key).map_or(&[], Vec::as_slice)
    }
}

#[cfg(test)]
mod sphere_tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(32))]
        #[test]
        fn candidates_contain_every_reaching_sphere(
            spheres in proptest::collection::vec(((-50.0f64..50.0, -50.0f64..50.0, -50.0f64..50.0), 0.5f64..12.0), 1..80),
            probes in proptest::collection::vec((-60.0f64..60.0, -60.0f64..60.0, -60.0f64..60.0), 1..50),
        ) {
            let s: Vec<(Vec3, f64)> = spheres.iter().map(|&((x, y, z), r)| (Vec3::new(x, y, z), r)).collect();
            let idx = SphereIndex::new(&s);
            for &(x, y, z) in &probes {
                let p = Vec3::new(x, y, z);
                let got = idx.candidates(&p);
                prop_assert!(got.windows(2).all(|w| w[0] < w[1]), "ascending");
                for (k, (c, r)) in s.iter().enumerate() {
                    if (p - c).norm() < *r {
                        prop_assert!(got.contains(&(k as u32)), "sphere {k} reaches {p:?} but is not listed");
                    }
                }
            }
        }
    }
}
