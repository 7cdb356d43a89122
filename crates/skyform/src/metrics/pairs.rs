//! The pairs of agents closer than `metrics.pair_range` at each step, for the separation
//! and encounter metrics, from a Verlet list (ours, a bookkeeping choice: the numbers
//! are those of an every-step search).
//!
//! Candidate pairs within `pair_range + skin` are found with the planner's
//! [`NeighbourGrid`] and kept until an agent has moved more than [`DRIFT`] × skin from
//! where it was then; each step only the candidates' exact distances are tested. A pair
//! closer than `pair_range` now was closer than `pair_range + 2 × DRIFT × skin` at the
//! rebuild, inside the candidates' radius with a margin of (1 − 2 DRIFT) × skin far above
//! the rounding of the distances (coordinates beyond [`FAR`] × `pair_range` rebuild every
//! step). The test each step is the grid's own, ‖p_j − p_i‖² < pair_range², so the pairs
//! and their distances are bit for bit those of a grid query every step.

use crate::math::Vec3;
use crate::planner::NeighbourGrid;

/// Skin of the candidate radius, as a fraction of `pair_range`.
const SKIN: f64 = 0.1;

/// The list is rebuilt once an agent moved more than this fraction of the skin.
const DRIFT: f64 = 0.45;

/// Coordinates beyond this many `pair_range`s from the origin rebuild every step, so the
/// rounding of a coordinate never approaches the margin.
const FAR: f64 = 1e9;

/// The close pairs of one run.
#[derive(Debug, Clone)]
pub struct ClosePairs {
    range: f64,
    grid: NeighbourGrid,
    /// positions at the last rebuild (empty before the first)
    anchor: Vec<Vec3>,
    /// pairs (i, j), i < j, within range + skin at the last rebuild
    candidates: Vec<(u32, u32)>,
    /// this step's pairs (i, j, ‖p_j − p_i‖), i < j, closer than the range
    close: Vec<(u32, u32, f64)>,
    /// rebuilds so far
    rebuilds: u64,
}

impl ClosePairs {
    /// Pairs closer than `range` (m, > 0).
    pub fn new(range: f64) -> Self {
        Self {
            range,
            grid: NeighbourGrid::new(),
            anchor: Vec::new(),
            candidates: Vec::new(),
            close: Vec::new(),
            rebuilds: 0,
        }
    }

    /// This step's pairs (i, j, distance), i < j, closer than the range, for the agents
    /// at `p` (non-finite positions have no pairs).
    pub fn update(&mut self, p: &[Vec3]) -> &[(u32, u32, f64)] {
        if self.stale(p) {
            self.rebuild(p);
        }
        let r2 = self.range * self.range;
        self.close.clear();
        for &(i, j) in &self.candidates {
            let d = p[j as usize] - p[i as usize];
            if d.norm_squared() < r2 {
                self.close.push((i, j, d.norm()));
            }
        }
        &self.close
    }

    /// An agent moved more than DRIFT × skin since the rebuild, or is far or not finite.
    fn stale(&self, p: &[Vec3]) -> bool {
        if self.anchor.len() != p.len() {
            return true;
        }
        let drift = DRIFT * SKIN * self.range;
        let far = FAR * self.range;
        p.iter().zip(&self.anchor).any(|(p, a)| {
            // written so a NaN is stale
            !((p - a).norm_squared() <= drift * drift && p.amax() <= far)
        })
    }

    fn rebuild(&mut self, p: &[Vec3]) {
        self.rebuilds += 1;
        self.anchor.clear();
        self.anchor.extend_from_slice(p);
        self.grid.build(p, self.range * (1.0 + SKIN));
        self.candidates.clear();
        for i in 0..p.len() {
            let candidates = &mut self.candidates;
            self.grid.for_each_pair_from(p, i, |j| {
                candidates.push((i.min(j) as u32, i.max(j) as u32));
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Random walks, some steps jumping far: every step the same pairs and distances
        /// (bits) as a brute-force search.
        #[test]
        fn the_pairs_are_every_steps_exact_pairs(
            start in proptest::collection::vec((-15.0f64..15.0, -15.0f64..15.0, -4.0f64..4.0), 2..60),
            moves in proptest::collection::vec((-0.02f64..0.02, -0.02f64..0.02, -0.02f64..0.02, 0usize..60), 1..60),
            range in 0.5f64..5.0,
        ) {
            let mut p: Vec<Vec3> = start.iter().map(|&(x, y, z)| Vec3::new(x, y, z)).collect();
            let mut pairs = ClosePairs::new(range);
            for (k, &(dx, dy, dz, who)) in moves.iter().enumerate() {
                // every agent drifts; one jumps by up to 40 × the step now and then
                let scale = if k % 7 == 3 { 40.0 } else { 1.0 };
                for (m, q) in p.iter_mut().enumerate() {
                    let s = if m == who % start.len() { scale } else { 1.0 };
                    *q += Vec3::new(dx, dy, dz) * (s * (1.0 + m as f64 * 0.01));
                }
                let got = pairs.update(&p).to_vec();
                let mut want = Vec::new();
                for i in 0..p.len() {
                    for j in i + 1..p.len() {
                        let d = p[j] - p[i];
                        if d.norm_squared() < range * range {
                            want.push((i as u32, j as u32, d.norm()));
                        }
                    }
                }
                let mut got = got;
                got.sort_by_key(|a| (a.0, a.1));
                prop_assert_eq!(got, want);
            }
        }
    }

    #[test]
    fn slow_agents_reuse_the_list_and_keep_exact_pairs() {
        // a 4 × 4 × 4 lattice at 0.9 × range, shearing by 2 mm per metre of height per
        // step: pairs appear and disappear while the list is rebuilt only every ≥ 8 steps
        let range = 1.0;
        let mut pairs = ClosePairs::new(range);
        let base: Vec<Vec3> = (0..64)
            .map(|k| Vec3::new((k % 4) as f64, (k / 4 % 4) as f64, (k / 16) as f64) * 0.9)
            .collect();
        let (mut seen_min, mut seen_max) = (usize::MAX, 0);
        for step in 0..400 {
            let p: Vec<Vec3> = base
                .iter()
                .map(|b| b + Vec3::new(b.z * 2e-3 * step as f64, 0.0, 0.0))
                .collect();
            let mut got = pairs.update(&p).to_vec();
            got.sort_by_key(|a| (a.0, a.1));
            let want: Vec<(u32, u32, f64)> = (0..64)
                .flat_map(|i| (i + 1..64).map(move |j| (i, j)))
                .filter(|&(i, j)| (p[j] - p[i]).norm_squared() < range * range)
                .map(|(i, j)| (i as u32, j as u32, (p[j] - p[i]).norm()))
                .collect();
            assert_eq!(got, want, "step {step}");
            seen_min = seen_min.min(want.len());
            seen_max = seen_max.max(want.len());
        }
        assert!(
            seen_min < seen_max,
            "the pair set changes: {seen_min} … {seen_max}"
        );
        // the top layer moves 5.4 mm per step, the drift limit is 45 mm: ≥ 8 steps
        // between rebuilds
        assert!(
            pairs.rebuilds > 1 && pairs.rebuilds <= 400 / 8 + 1,
            "{} rebuilds in 400 steps",
            pairs.rebuilds
        );
    }

    #[test]
    fn a_non_finite_agent_has_no_pairs_and_the_others_keep_theirs() {
        let mut pairs = ClosePairs::new(1.0);
        let mut p = vec![
            Vec3::zeros(),
            Vec3::new(0.5, 0.0, 0.0),
            Vec3::new(0.0, 0.5, 0.0),
        ];
        assert_eq!(pairs.update(&p).len(), 3);
        p[1].x = f64::NAN;
        assert_eq!(pairs.update(&p), &[(0, 2, 0.5)]);
    }
}
