//! A static index of spheres (obstacles' spheres of influence) for "which spheres can
//! influence this point", on a uniform grid of hashed cells.

use super::grid::cell_index;
use crate::math::Vec3;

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

    /// The index of obstacles' spheres of influence: each one's bounding sphere grown by
    /// `reach`. `None` when an obstacle moves or is unbounded (a plane, an unbounded
    /// cylinder): those are scanned, not indexed.
    pub fn of_obstacles(obstacles: &[super::Obstacle], reach: f64) -> Option<Self> {
        let spheres: Option<Vec<(Vec3, f64)>> = obstacles
            .iter()
            .map(|o| {
                let r = o.solid().bounding_radius();
                (o.velocity.is_none() && r.is_finite()).then(|| (Vec3::from(o.center), r + reach))
            })
            .collect();
        spheres.map(|s| Self::new(&s))
    }

    /// The cell edge: points whose coordinates divided by it have the same floors share
    /// their candidates.
    pub fn cell_edge(&self) -> f64 {
        self.cell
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
