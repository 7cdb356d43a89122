//! Scene generators (ours): `[world.forest]` — vertical cylinders ("trunks") at random in
//! a rectangle — and `[world.urban]` — a street grid of boxes ("buildings"). They are
//! expanded into `[[obstacles]]` when the scenario is loaded: the generated obstacles follow
//! the file's own, `world.generated` counts them, and a file written back (summary.json
//! `parameters`, a Monte Carlo sample) lists them, so a run can be reproduced from either
//! the generator's table or the list. Placement draws from one ChaCha8 stream of the
//! generator's `seed`: the same table gives the same obstacles on every machine.

use crate::math::Vec3;
use crate::planner::shape::ShapeKind;
use crate::planner::Obstacle;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// `[world.forest]`: trunks (vertical cylinders) standing in a rectangle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ForestFile {
    /// The rectangle [[x_min, y_min], [x_max, y_max]] the trunks' axes stand in (m).
    pub area: [[f64; 2]; 2],
    /// Number of trunks (give this or `density`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Trunks per 100 m² of `area` (give this or `count`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density: Option<f64>,
    /// Trunk radius range [lo, hi] (m), drawn uniformly (lo = hi: one radius).
    pub radius: [f64; 2],
    /// Trunk height (m). Default 30.
    #[serde(default = "default_height")]
    pub height: f64,
    /// Height z of the trunks' feet (m). Default 0.
    #[serde(default)]
    pub base: f64,
    /// Least free distance between two trunks' surfaces (m). Default 2.
    #[serde(default = "default_gap")]
    pub gap: f64,
    /// Least horizontal distance from a trunk's surface to every agent's start (m).
    /// Default 3.
    #[serde(default = "default_clear")]
    pub keep_clear: f64,
    /// Least horizontal distance from a trunk's surface to every agent's reference path
    /// ξ_r(t) + offset, 0 ≤ t ≤ duration (m). Default 0: trunks may stand on the path.
    #[serde(default)]
    pub corridor: f64,
    /// Seed of the placement. Default 0.
    #[serde(default)]
    pub seed: u64,
}

fn default_height() -> f64 {
    30.0
}
fn default_gap() -> f64 {
    2.0
}
fn default_clear() -> f64 {
    3.0
}

/// `[world.urban]`: a grid of `blocks` boxes with streets between them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UrbanFile {
    /// The grid's lower corner [x, y] (m): the first building's corner.
    pub origin: [f64; 2],
    /// Buildings along x and y.
    pub blocks: [u64; 2],
    /// A building's footprint [x, y] (m).
    pub block: [f64; 2],
    /// Street width between two buildings (m).
    pub street: f64,
    /// Building height range [lo, hi] (m), drawn uniformly per building (lo = hi: one
    /// height).
    pub height: [f64; 2],
    /// Height z of the street (m). Default 0.
    #[serde(default)]
    pub base: f64,
    /// Seed of the heights. Default 0.
    #[serde(default)]
    pub seed: u64,
}

/// Most obstacles one generator may place.
pub const MAX_OBSTACLES: u64 = 5000;

/// Placement attempts per trunk before the forest is refused.
const ATTEMPTS: usize = 500;

/// A problem with a generator's table: (field, message).
pub type Problem = (String, String);

fn draw(rng: &mut ChaCha8Rng, [lo, hi]: [f64; 2]) -> f64 {
    if hi > lo {
        rng.random_range(lo..=hi)
    } else {
        lo
    }
}

fn range_ok(out: &mut Vec<Problem>, path: &str, [lo, hi]: [f64; 2], unit: &str) {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
        out.push((
            path.into(),
            format!("= [{lo}, {hi}] {unit}; allowed [lo, hi] with 0 < lo <= hi"),
        ));
    }
}

fn positive(out: &mut Vec<Problem>, path: &str, v: f64, unit: &str, zero: bool) {
    let ok = v.is_finite() && (v > 0.0 || (zero && v == 0.0));
    if !ok {
        let allowed = if zero { ">= 0" } else { "> 0" };
        out.push((path.into(), format!("= {v} {unit}; allowed {allowed}")));
    }
}

/// Horizontal distance from (x, y) to the segment a–b.
fn to_segment(x: f64, y: f64, a: &Vec3, b: &Vec3) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let l2 = dx * dx + dy * dy;
    let s = if l2 > 0.0 {
        (((x - a.x) * dx + (y - a.y) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((x - a.x - s * dx).powi(2) + (y - a.y - s * dy).powi(2)).sqrt()
}

impl ForestFile {
    /// The number of trunks asked for (`count`, or `density` × area / 100 m², rounded).
    pub fn trees(&self) -> u64 {
        match (self.count, self.density) {
            (Some(n), _) => n,
            (None, Some(d)) => {
                let [[x0, y0], [x1, y1]] = self.area;
                (d * (x1 - x0) * (y1 - y0) / 100.0).round().max(0.0) as u64
            }
            (None, None) => 0,
        }
    }

    /// The table's problems (fields named `world.forest.*`).
    pub fn check(&self) -> Vec<Problem> {
        let mut out = Vec::new();
        let p = |k: &str| format!("world.forest.{k}");
        let [[x0, y0], [x1, y1]] = self.area;
        if !([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1) {
            out.push((
                p("area"),
                format!(
                    "= [[{x0}, {y0}], [{x1}, {y1}]] m; allowed [[x_min, y_min], [x_max, y_max]] \
                     with x_min < x_max, y_min < y_max"
                ),
            ));
        }
        match (self.count, self.density) {
            (Some(_), Some(_)) => out.push((
                p("density"),
                "is given with count; give one of count and density".into(),
            )),
            (None, None) => out.push((p("count"), "is missing; give count or density".into())),
            (None, Some(d)) => positive(&mut out, &p("density"), d, "per 100 m²", false),
            _ => {}
        }
        if out.is_empty() && self.trees() > MAX_OBSTACLES {
            out.push((
                p(if self.count.is_some() {
                    "count"
                } else {
                    "density"
                }),
                format!(
                    "asks for {} trunks; allowed at most {MAX_OBSTACLES}",
                    self.trees()
                ),
            ));
        }
        range_ok(&mut out, &p("radius"), self.radius, "m");
        positive(&mut out, &p("height"), self.height, "m", false);
        if !self.base.is_finite() {
            out.push((p("base"), format!("= {} m; allowed finite", self.base)));
        }
        positive(&mut out, &p("gap"), self.gap, "m", true);
        positive(&mut out, &p("keep_clear"), self.keep_clear, "m", true);
        positive(&mut out, &p("corridor"), self.corridor, "m", true);
        out
    }

    /// The trunks (the table must have passed [`Self::check`]). `starts` are the agents'
    /// starts, `paths` each agent's reference path as points (consecutive points joined by
    /// segments). Fails with a message naming `count` or `density` when the trunks do not
    /// fit: after [`ATTEMPTS`] draws for one trunk, none kept its distances.
    pub fn place(&self, starts: &[Vec3], paths: &[Vec<Vec3>]) -> Result<Vec<Obstacle>, Problem> {
        let n = self.trees() as usize;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let [[x0, y0], [x1, y1]] = self.area;
        let mut placed: Vec<(f64, f64, f64)> = Vec::with_capacity(n);
        for _ in 0..n {
            let mut ok = None;
            for _ in 0..ATTEMPTS {
                let x = rng.random_range(x0..=x1);
                let y = rng.random_range(y0..=y1);
                let r = draw(&mut rng, self.radius);
                let free = placed.iter().all(|&(u, v, q)| {
                    ((x - u).powi(2) + (y - v).powi(2)).sqrt() >= r + q + self.gap
                }) && starts
                    .iter()
                    .all(|s| ((x - s.x).powi(2) + (y - s.y).powi(2)).sqrt() >= r + self.keep_clear)
                    && (self.corridor == 0.0
                        || paths.iter().all(|path| {
                            path.windows(2)
                                .all(|w| to_segment(x, y, &w[0], &w[1]) >= r + self.corridor)
                        }));
                if free {
                    ok = Some((x, y, r));
                    break;
                }
            }
            match ok {
                Some(t) => placed.push(t),
                None => {
                    let field = if self.count.is_some() {
                        "count"
                    } else {
                        "density"
                    };
                    return Err((
                        format!("world.forest.{field}"),
                        format!(
                            "asks for {n} trunks, but only {} fit in the area with gap {} m, \
                             keep_clear {} m and corridor {} m (seed {}); allowed fewer trunks, \
                             a larger area or smaller distances",
                            placed.len(),
                            self.gap,
                            self.keep_clear,
                            self.corridor,
                            self.seed
                        ),
                    ));
                }
            }
        }
        Ok(placed
            .into_iter()
            .map(|(x, y, r)| {
                let mut o = Obstacle::sphere([x, y, self.base + 0.5 * self.height], r);
                o.shape = ShapeKind::Cylinder;
                o.height = Some(self.height);
                o
            })
            .collect())
    }
}

impl UrbanFile {
    /// The table's problems (fields named `world.urban.*`).
    pub fn check(&self) -> Vec<Problem> {
        let mut out = Vec::new();
        let p = |k: &str| format!("world.urban.{k}");
        if !self.origin.iter().all(|v| v.is_finite()) {
            out.push((
                p("origin"),
                format!("= {:?} m; allowed two finite numbers", self.origin),
            ));
        }
        let [nx, ny] = self.blocks;
        if nx == 0 || ny == 0 || nx.saturating_mul(ny) > MAX_OBSTACLES {
            out.push((
                p("blocks"),
                format!("= [{nx}, {ny}]; allowed each >= 1, at most {MAX_OBSTACLES} in all"),
            ));
        }
        positive(&mut out, &p("block[0]"), self.block[0], "m", false);
        positive(&mut out, &p("block[1]"), self.block[1], "m", false);
        positive(&mut out, &p("street"), self.street, "m", false);
        range_ok(&mut out, &p("height"), self.height, "m");
        if !self.base.is_finite() {
            out.push((p("base"), format!("= {} m; allowed finite", self.base)));
        }
        out
    }

    /// The buildings, row by row along x (the table must have passed [`Self::check`]):
    /// building (i, j) spans x ∈ origin.x + i (block.x + street) + [0, block.x], likewise
    /// in y, and z ∈ base + [0, h], h drawn from `height`.
    pub fn place(&self) -> Vec<Obstacle> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let [bx, by] = self.block;
        let mut out = Vec::with_capacity((self.blocks[0] * self.blocks[1]) as usize);
        for j in 0..self.blocks[1] {
            for i in 0..self.blocks[0] {
                let h = draw(&mut rng, self.height);
                let x = self.origin[0] + i as f64 * (bx + self.street) + 0.5 * bx;
                let y = self.origin[1] + j as f64 * (by + self.street) + 0.5 * by;
                let mut o = Obstacle::sphere([x, y, self.base + 0.5 * h], 0.0);
                o.shape = ShapeKind::Box;
                o.size = Some([bx, by, h]);
                out.push(o);
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn forest(count: u64) -> ForestFile {
        ForestFile {
            area: [[0.0, 0.0], [20.0, 20.0]],
            count: Some(count),
            density: None,
            radius: [0.2, 0.5],
            height: 10.0,
            base: 0.0,
            gap: 2.0,
            keep_clear: 3.0,
            corridor: 0.0,
            seed: 7,
        }
    }

    fn ground(o: &Obstacle) -> Vec3 {
        Vec3::new(o.center[0], o.center[1], 0.0)
    }

    #[test]
    fn trunks_keep_their_gap_the_starts_and_the_corridor_clear_and_repeat_with_the_seed() {
        let start = [Vec3::new(10.0, 10.0, 5.0)];
        // a path along y = 2 m
        let path = vec![vec![Vec3::new(-5.0, 2.0, 5.0), Vec3::new(25.0, 2.0, 5.0)]];
        let mut f = forest(12);
        f.corridor = 1.5;
        let a = f.place(&start, &path).expect("fits");
        assert_eq!(a, f.place(&start, &path).expect("fits"));
        assert_eq!(a.len(), 12);
        for (i, p) in a.iter().enumerate() {
            assert!((ground(p) - Vec3::new(10.0, 10.0, 0.0)).norm() >= p.radius + 3.0);
            assert!((p.center[1] - 2.0).abs() >= p.radius + 1.5, "{p:?}");
            assert!((0.2..=0.5).contains(&p.radius));
            for q in &a[i + 1..] {
                assert!((ground(p) - ground(q)).norm() >= p.radius + q.radius + 2.0);
            }
            assert_eq!((p.center[2], p.height), (5.0, Some(10.0)));
            assert_eq!(p.shape, ShapeKind::Cylinder);
        }
        // another seed, another forest
        f.seed = 8;
        assert_ne!(a, f.place(&start, &path).unwrap());
    }

    #[test]
    fn a_forest_too_dense_for_its_area_is_refused_naming_the_count() {
        // 400 m², trunks ≥ 2.4 m apart: far fewer than 500 fit
        let (field, msg) = forest(500).place(&[], &[]).unwrap_err();
        assert_eq!(field, "world.forest.count");
        assert!(msg.contains("asks for 500 trunks"), "{msg}");
        // density = 1 per 100 m² of 400 m² → 4 trunks
        let mut f = forest(0);
        (f.count, f.density) = (None, Some(1.0));
        assert_eq!(f.trees(), 4);
        assert!(f.check().is_empty());
    }

    #[test]
    fn bad_forest_and_urban_tables_name_the_field() {
        let mut f = forest(3);
        f.radius = [0.0, 0.5];
        f.density = Some(1.0);
        f.area = [[0.0, 0.0], [0.0, 5.0]];
        let fields: Vec<String> = f.check().into_iter().map(|p| p.0).collect();
        assert_eq!(
            fields,
            [
                "world.forest.area",
                "world.forest.density",
                "world.forest.radius"
            ]
        );
        let mut u = UrbanFile {
            origin: [0.0, 0.0],
            blocks: [0, 2],
            block: [10.0, -1.0],
            street: 0.0,
            height: [5.0, 4.0],
            base: 0.0,
            seed: 0,
        };
        let fields: Vec<String> = u.check().into_iter().map(|p| p.0).collect();
        assert_eq!(
            fields,
            [
                "world.urban.blocks",
                "world.urban.block[1]",
                "world.urban.street",
                "world.urban.height"
            ]
        );
        (u.blocks, u.block, u.street, u.height) = ([2, 2], [10.0, 10.0], 5.0, [5.0, 5.0]);
        assert!(u.check().is_empty());
    }

    #[test]
    fn a_street_grid_puts_its_buildings_a_block_and_a_street_apart() {
        let u = UrbanFile {
            origin: [-5.0, 0.0],
            blocks: [3, 2],
            block: [10.0, 20.0],
            street: 6.0,
            height: [8.0, 30.0],
            base: 1.0,
            seed: 4,
        };
        let b = u.place();
        assert_eq!(b.len(), 6);
        assert_eq!(b, u.place());
        // building (2, 1): x from -5 + 2·16 = 27 to 37, y from 26 to 46
        let last = b[5];
        assert_eq!((last.center[0], last.center[1]), (32.0, 36.0));
        for o in &b {
            let s = o.size.unwrap();
            assert_eq!((s[0], s[1]), (10.0, 20.0));
            assert!((8.0..=30.0).contains(&s[2]));
            assert_eq!(o.center[2], 1.0 + 0.5 * s[2]);
            // the street between two buildings is free: its midline is 3 m from both
            assert!(
                o.distance(&Vec3::new(o.center[0] + 8.0, o.center[1], 2.0), 0.0) >= 3.0 - 1e-12
            );
        }
    }
}
