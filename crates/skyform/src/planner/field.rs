//! The planner's field terms of eq 16–22, written once for any [`Real`]: the obstacle
//! push ς_o (eq 20–22) with the repulsion magnitude |φ′| (eq 17), the attraction and Γ
//! itself. At `f64` they are [`Apf::acceleration`]'s; at [`crate::math::lanes::F`] they
//! are a block of the batched kernel's, each lane the bits of the one-agent code.

use super::apf::{Apf, Obstacle, VfMode};
use crate::math::{Mask, Real, Vec3, V3};

/// |φ′(X)| = k_ς (1/X − 1/R_ς)/X² for X < R_ς, else 0 (eq 17, with its square:
/// docs/errata.md); X is floored at `min_distance`. A NaN X is not "beyond".
#[inline(always)]
pub fn magnitude<R: Real>(apf: &Apf, x: R) -> R {
    let pr = &apf.params;
    let r = pr.range;
    let beyond = x.lt(R::splat(r)).or(x.is_nan()).invert();
    let xm = x.max(R::splat(pr.min_distance));
    let m = (R::splat(1.0) / xm - 1.0 / r) * pr.k_rep / (xm * xm);
    R::select(beyond, R::zero(), m)
}

/// ς_o at time `t`: the outward push of every obstacle whose surface is within R_ς of `p`
/// (eq 20–22; for shapes other than spheres the distance and normal of §3.14).
/// With a sphere index, the lanes in one cell of it (the same key, so the same list) walk
/// their candidate list together, masked to them. Obstacles outside a lane's reach add
/// nothing to it (a select, not an addition of zero), so a lane's sum is the one-agent sum.
#[inline(always)]
pub fn obstacle_push<R: Real>(apf: &Apf, p: &V3<R>, t: f64) -> V3<R> {
    let obstacles = apf.obstacles();
    let mut f = V3::zero();
    match apf.obstacle_cell() {
        None => {
            let all = R::mask_from_fn(|_| true);
            for o in obstacles {
                add_push(apf, o, p, t, &mut f, all);
            }
        }
        Some(edge) => {
            let c = [p.x, p.y, p.z].map(|x| (x / edge).floor());
            let mut done = R::mask_from_fn(|_| false);
            for k in 0..R::LANES {
                if done.lane(k) {
                    continue;
                }
                let group =
                    R::mask_from_fn(|j| j == k || (0..3).all(|a| c[a].lane(j) == c[a].lane(k)));
                let list = apf.obstacle_candidates(&p.lane(k)).unwrap_or(&[]);
                for &o in list {
                    add_push(apf, &obstacles[o as usize], p, t, &mut f, group);
                }
                done = done.or(group);
            }
        }
    }
    f
}

/// One obstacle's push added to the lanes of `lanes` that it reaches: rejected where
/// ‖d‖² ≥ (r_o + R_ς)² or d = 0 (a NaN lane is not rejected).
#[inline(always)]
fn add_push<R: Real>(apf: &Apf, o: &Obstacle, p: &V3<R>, t: f64, f: &mut V3<R>, lanes: R::Mask) {
    if !o.is_static_sphere() {
        return add_shape_push(apf, o, p, t, f, lanes);
    }
    let d = p.minus(&V3::splat(&Vec3::from(o.center)));
    let n2 = d.dot(&d);
    let reach = o.radius + apf.params.range;
    let keep = n2
        .lt(R::splat(reach * reach))
        .or(n2.is_nan())
        .and(n2.eq(R::zero()).invert())
        .and(lanes);
    if !keep.any() {
        return;
    }
    let n = n2.sqrt();
    let push = d.scale(magnitude(apf, n - o.radius) / n);
    *f = V3::select(keep, &f.plus(&push), f);
}

/// One obstacle's push of another shape, or moving (§3.14): |φ′(X)| along the outward
/// normal, X the signed distance to the surface at time `t`, added to the lanes of
/// `lanes` within R_ς of it (a NaN lane is not rejected; no direction, no push).
#[inline(always)]
fn add_shape_push<R: Real>(
    apf: &Apf,
    o: &Obstacle,
    p: &V3<R>,
    t: f64,
    f: &mut V3<R>,
    lanes: R::Mask,
) {
    let (x, normal) = o.solid().distance(&o.center_at(t), p);
    let none = normal.dot(&normal).eq(R::zero());
    let keep = x
        .lt(R::splat(apf.params.range))
        .or(x.is_nan())
        .and(none.invert())
        .and(lanes);
    if !keep.any() {
        return;
    }
    let push = normal.scale(magnitude(apf, x));
    *f = V3::select(keep, &f.plus(&push), f);
}

/// The attraction c₁(ξʳ − ξᵈ) + c₂(ξ̇ʳ − ξ̇ᵈ) of eq 16, the position term capped at
/// c₁·`attraction_limit` when that is set.
#[inline(always)]
pub fn attraction<R: Real>(apf: &Apf, p: &V3<R>, v: &V3<R>, rp: &V3<R>, rv: &V3<R>) -> V3<R> {
    let pr = &apf.params;
    let mut e = rp.minus(p);
    if let Some(limit) = pr.attraction_limit {
        let n = e.norm();
        let far = n.gt(R::splat(limit));
        if far.any() {
            e = V3::select(far, &e.scale(R::splat(limit) / n), &e);
        }
    }
    e.scale1(pr.c1).plus(&rv.minus(v).scale1(pr.c2))
}

/// Γ of eq 16 at time `t` for planned state (`p`, `v`) and reference (`rp`, `rv`), given the held
/// inter-agent push and each lane's virtual-force mode: ς + ς_o, the virtual forces of
/// the lanes whose mode is on (rare: per lane), and the attraction unless the rule
/// suspends it while a virtual force acts.
#[inline(always)]
pub fn gamma<R: Real>(
    apf: &Apf,
    (p, v): (&V3<R>, &V3<R>),
    (rp, rv): (&V3<R>, &V3<R>),
    inter_push: &V3<R>,
    modes: &[VfMode],
    t: f64,
) -> V3<R> {
    debug_assert_eq!(modes.len(), R::LANES);
    let obs = obstacle_push(apf, p, t);
    let mut g = inter_push.plus(&obs);
    for (k, &mode) in modes.iter().enumerate() {
        if mode.any() {
            let mut gk = g.lane(k);
            // keep-right's ι is in the held term already; cbf has none
            if mode.inter && apf.adds_inter_iota() {
                gk += apf.virtual_force(&inter_push.lane(k), &rv.lane(k), false);
            }
            if mode.obstacle {
                gk += apf.virtual_force(&obs.lane(k), &rv.lane(k), true);
            }
            g.set_lane(k, &gk);
        }
    }
    // the paper's rules suspend the attraction (c₁ = c₂ = 0) while ι acts; detour,
    // keep-right and cbf keep it
    let attract = R::mask_from_fn(|k| !modes[k].any() || !apf.suspends_attraction());
    let with = g.plus(&attraction(apf, p, v, rp, rv));
    V3::select(attract, &with, &g)
}
