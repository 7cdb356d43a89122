//! The planner's Γ (eq 16) at each RK4 stage, lane-wise: the obstacle push (eq 20–22)
//! and the attraction over a block, with the same operations in the same order as
//! [`Apf::acceleration`], so each lane gives the scalar code's bits (tested). The
//! virtual forces ι, ι_o of lanes whose mode is on (rare) are added per lane by the
//! scalar code.

use super::lanes::{F, M, V3};
use crate::math::Vec3;
use crate::planner::{Apf, VfMode};

/// ς_{i,o} of every lane (`Apf::obstacle_push`). Obstacles outside a lane's reach add
/// nothing to it (a select, not an addition of zero), so a lane's sum is the scalar sum.
#[inline(always)]
pub fn obstacle_push<const W: usize>(apf: &Apf, p: &V3<W>) -> V3<W> {
    let obstacles = apf.obstacles();
    let mut f = V3::zero();
    match apf.obstacle_cell() {
        None => {
            for o in obstacles {
                add_push(apf, o, p, &mut f);
            }
        }
        Some(edge) => {
            // the lanes in one cell of the index (the same floors of p / edge: the same
            // key, so the same list) walk their list together, masked to them; a block of
            // a formation's row spans a few cells
            let c = [p.x, p.y, p.z].map(|x| (x / edge).floor());
            let mut done = M::from_fn(|_| false);
            for k in 0..W {
                if done.lane(k) {
                    continue;
                }
                let group = M::from_fn(|j| (0..3).all(|a| c[a].0[j] == c[a].0[k]))
                    .or(M::from_fn(|j| j == k));
                let list = apf.obstacle_candidates(&p.lane(k)).unwrap_or(&[]);
                for &o in list {
                    add_masked_push(apf, &obstacles[o as usize], p, &mut f, group);
                }
                done = done.or(group);
            }
        }
    }
    f
}

/// `Apf::add_obstacle_push` lane-wise.
#[inline(always)]
fn add_push<const W: usize>(apf: &Apf, o: &crate::planner::Obstacle, p: &V3<W>, f: &mut V3<W>) {
    add_masked_push(apf, o, p, f, M::from_fn(|_| true));
}

/// `Apf::add_obstacle_push` in the lanes of `lanes`.
#[inline(always)]
fn add_masked_push<const W: usize>(
    apf: &Apf,
    o: &crate::planner::Obstacle,
    p: &V3<W>,
    f: &mut V3<W>,
    lanes: M<W>,
) {
    let pr = &apf.params;
    let d = p.minus(&V3::splat(&Vec3::from(o.center)));
    let n2 = d.dot(&d);
    let reach = o.radius + pr.range;
    // the scalar code rejects n2 ≥ reach² and n2 = 0 (a NaN lane is not rejected)
    let reach2 = F::splat(reach * reach);
    let keep = n2
        .lt(reach2)
        .or(n2.is_nan())
        .and(n2.eq(F::zero()).invert())
        .and(lanes);
    if !keep.any() {
        return;
    }
    let n = n2.sqrt();
    let push = d.scale(magnitude(apf, n - o.radius) / n);
    *f = select3(keep, &f.plus(&push), f);
}

/// |φ′(X)| (`Apf::magnitude`) lane-wise.
#[inline(always)]
pub(super) fn magnitude<const W: usize>(apf: &Apf, x: F<W>) -> F<W> {
    let pr = &apf.params;
    let r = pr.range;
    let beyond = x.lt(F::splat(r)).or(x.is_nan()).invert();
    let xm = x.max(F::splat(pr.min_distance));
    let m = pr.k_rep * (1.0 / xm - 1.0 / r) / (xm * xm);
    beyond.select(F::zero(), m)
}

#[inline(always)]
pub(super) fn select3<const W: usize>(m: M<W>, a: &V3<W>, b: &V3<W>) -> V3<W> {
    V3::new(m.select(a.x, b.x), m.select(a.y, b.y), m.select(a.z, b.z))
}

/// The attraction c₁(ξʳ − ξᵈ) + c₂(ξ̇ʳ − ξ̇ᵈ) (`Apf::attraction`) lane-wise.
#[inline(always)]
pub fn attraction<const W: usize>(
    apf: &Apf,
    p: &V3<W>,
    v: &V3<W>,
    rp: &V3<W>,
    rv: &V3<W>,
) -> V3<W> {
    let pr = &apf.params;
    let mut e = rp.minus(p);
    if let Some(limit) = pr.attraction_limit {
        let n = e.norm();
        let far = n.gt(F::splat(limit));
        if far.any() {
            e = select3(far, &e.scale(limit / n), &e);
        }
    }
    e.scale1(pr.c1).plus(&rv.minus(v).scale1(pr.c2))
}

/// Γ of eq 16 (`Apf::acceleration`) for a block: planned state (`p`, `v`), the reference
/// (`rp`, `rv`), and per lane the held inter-agent push and mode.
#[inline(always)]
pub fn gamma<const W: usize>(
    apf: &Apf,
    p: &V3<W>,
    v: &V3<W>,
    rp: &V3<W>,
    rv: &V3<W>,
    inter_push: &V3<W>,
    modes: &[VfMode; W],
) -> V3<W> {
    let obs = obstacle_push(apf, p);
    let mut g = inter_push.plus(&obs);
    for (k, &mode) in modes.iter().enumerate() {
        if mode.any() {
            let mut gk = g.lane(k);
            if mode.inter && apf.adds_inter_iota() {
                gk += apf.virtual_force(&inter_push.lane(k), &rv.lane(k), false);
            }
            if mode.obstacle {
                gk += apf.virtual_force(&obs.lane(k), &rv.lane(k), true);
            }
            g.set_lane(k, &gk);
        }
    }
    let attract = M::from_fn(|k| !modes[k].any() || !apf.suspends_attraction());
    let with = g.plus(&attraction(apf, p, v, rp, rv));
    select3(attract, &with, &g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{ApfParams, Obstacle, VirtualForceRule};
    use crate::reference::RefPoint;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Γ lane-wise equals `Apf::acceleration` bit for bit, with and without the sphere
    /// index, the attraction limit, every rule and mode, at points in and out of reach.
    #[test]
    fn lane_gamma_is_the_scalar_gamma_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let rules = [
            VirtualForceRule::Paper,
            VirtualForceRule::HeadOn,
            VirtualForceRule::Detour,
            VirtualForceRule::KeepRight,
            VirtualForceRule::Cbf,
        ];
        for count in [3, 20] {
            let obstacles: Vec<Obstacle> = (0..count)
                .map(|_| Obstacle {
                    center: [
                        rng.random_range(-10.0..10.0),
                        rng.random_range(-10.0..10.0),
                        rng.random_range(-5.0..5.0),
                    ],
                    radius: rng.random_range(0.5..2.0),
                })
                .collect();
            for (r, rule) in rules.iter().enumerate() {
                let mut params = ApfParams::default();
                params.virtual_force.rule = *rule;
                params.attraction_limit = (r % 2 == 0).then_some(1.5);
                let apf = Apf::new(params, obstacles.clone());
                for _ in 0..200 {
                    let mut v3 = |s: f64| {
                        Vec3::new(
                            rng.random_range(-s..s),
                            rng.random_range(-s..s),
                            rng.random_range(-s..s),
                        )
                    };
                    // a block spread over a few metres (often one index cell, not always)
                    let base = v3(10.0);
                    let lanes: Vec<(Vec3, Vec3, RefPoint, Vec3)> = (0..8)
                        .map(|_| {
                            let p = base + v3(2.0);
                            let r = RefPoint {
                                p: p + v3(3.0),
                                v: v3(1.0),
                                a: Vec3::zeros(),
                            };
                            (p, v3(1.0), r, v3(5.0))
                        })
                        .collect();
                    let modes: [VfMode; 8] = std::array::from_fn(|_| VfMode {
                        inter: rng.random_bool(0.3),
                        obstacle: rng.random_bool(0.3),
                    });
                    let mut lv = [V3::<8>::zero(); 5];
                    for (k, (p, v, r, ip)) in lanes.iter().enumerate() {
                        for (x, y) in lv.iter_mut().zip([p, v, &r.p, &r.v, ip]) {
                            x.set_lane(k, y);
                        }
                    }
                    let g = gamma(&apf, &lv[0], &lv[1], &lv[2], &lv[3], &lv[4], &modes);
                    for (k, (p, v, r, ip)) in lanes.iter().enumerate() {
                        let want = apf.acceleration(p, v, r, ip, modes[k]);
                        let got = g.lane(k);
                        assert!(
                            want.iter()
                                .zip(got.iter())
                                .all(|(a, b)| a.to_bits() == b.to_bits()),
                            "{rule:?}, {count} obstacles, lane {k}: {got:?} != {want:?}"
                        );
                    }
                }
            }
        }
    }
}
