//! Uniform neighbour grid: points are bucketed by the hash of their cell (edge = the
//! search radius) with a counting sort, so building is O(N) and a query visits the
//! 27 cells around a point. Within a bucket points keep ascending index order, so the
//! visiting order — and every sum built from it — is deterministic.

use crate::math::Vec3;

/// A uniform grid over a point cloud.
#[derive(Debug, Clone, Default)]
pub struct NeighbourGrid {
    cell: f64,
    mask: usize,
    /// bucket b holds entries[start[b]..start[b + 1]]
    start: Vec<u32>,
    entries: Vec<u32>,
    /// cell of each point (by point index)
    cells: Vec<[i64; 3]>,
}

fn hash(c: &[i64; 3], mask: usize) -> usize {
    let h = (c[0].wrapping_mul(73_856_093))
        ^ (c[1].wrapping_mul(19_349_663))
        ^ (c[2].wrapping_mul(83_492_791));
    (h as u64 as usize) & mask
}

impl NeighbourGrid {
    /// An empty grid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Rebuilds the grid over `points` with cell edge `cell` (the search radius).
    /// Non-finite points are left out.
    pub fn build(&mut self, points: &[Vec3], cell: f64) {
        let n = points.len();
        self.cell = cell;
        let buckets = (2 * n).next_power_of_two().max(16);
        self.mask = buckets - 1;
        self.cells.clear();
        self.cells.extend(points.iter().map(|p| {
            if p.iter().all(|x| x.is_finite()) {
                [
                    cell_index(p.x, cell),
                    cell_index(p.y, cell),
                    cell_index(p.z, cell),
                ]
            } else {
                [i64::MIN; 3]
            }
        }));
        self.start.clear();
        self.start.resize(buckets + 1, 0);
        for c in &self.cells {
            if c[0] != i64::MIN {
                self.start[hash(c, self.mask) + 1] += 1;
            }
        }
        for b in 0..buckets {
            self.start[b + 1] += self.start[b];
        }
        self.entries.clear();
        self.entries.resize(self.start[buckets] as usize, 0);
        let mut fill = self.start.clone();
        for (i, c) in self.cells.iter().enumerate() {
            if c[0] != i64::MIN {
                let b = hash(c, self.mask);
                self.entries[fill[b] as usize] = i as u32;
                fill[b] += 1;
            }
        }
    }

    /// Calls `f(j)` for every point j ≠ `i` with ‖p_j − p_i‖ < cell edge.
    pub fn for_each_neighbour(&self, points: &[Vec3], i: usize, mut f: impl FnMut(usize)) {
        let c = self.cells[i];
        if c[0] == i64::MIN {
            return;
        }
        let r2 = self.cell * self.cell;
        let p = points[i];
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let q = [c[0] + dx, c[1] + dy, c[2] + dz];
                    let b = hash(&q, self.mask);
                    for &j in &self.entries[self.start[b] as usize..self.start[b + 1] as usize] {
                        let j = j as usize;
                        if j != i && self.cells[j] == q && (points[j] - p).norm_squared() < r2 {
                            f(j);
                        }
                    }
                }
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
            for i in 0..points.len() {
                let mut got = Vec::new();
                g.for_each_neighbour(&points, i, |j| got.push(j));
                got.sort_unstable();
                let want: Vec<usize> = (0..points.len())
                    .filter(|&j| j != i && (points[j] - points[i]).norm_squared() < radius * radius)
                    .collect();
                prop_assert_eq!(got, want);
            }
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
    cells: std::collections::HashMap<[i64; 3], Vec<u32>>,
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
        let mut cells: std::collections::HashMap<[i64; 3], Vec<u32>> =
            std::collections::HashMap::new();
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
