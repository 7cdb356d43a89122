//! The planner's held inter-agent term (eq 18–19, and the `keep-right` rule's K1–K3)
//! lane-wise: [`Apf::interaction`] for a block. Each lane's neighbours come from the
//! neighbour grid in the grid's own visiting order; the pair terms of the k-th
//! neighbours of all lanes are then computed at once, and added to a lane only where that
//! lane has a k-th neighbour (a select, not an addition of zero), so each lane's sum has
//! the scalar sum's operations in its order and gives its bits (tested). The CBF rule,
//! whose correction is a per-agent quadratic programme, stays with the scalar code.

use crate::math::lanes::{F, M, V3};
use crate::math::Vec3;
use crate::planner::field::{attraction, magnitude, obstacle_push};
use crate::planner::{Apf, Gate, Neighbours, VfMode, VirtualForceRule};

/// The neighbour lists of one block (reused across blocks: no allocation per step).
#[derive(Debug, Default)]
pub(in crate::sim) struct Lists {
    /// every lane's neighbours' states, lane after lane
    js: Vec<(Vec3, Vec3)>,
}

/// Whether [`interaction`] handles `apf`'s rule (all but `cbf`).
pub fn lane_wise(apf: &Apf) -> bool {
    apf.params.virtual_force.rule != VirtualForceRule::Cbf
}

/// The held inter-agent term and the virtual-force mode of every lane (agent
/// `first + lane`) at planned state (`p`, `v`) with reference (`rp`, `rv`): bit for bit
/// [`Apf::interaction`] for every rule but `cbf`. Lanes with `live[lane]` false get
/// zero and the default mode.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(super) fn interaction<const W: usize>(
    apf: &Apf,
    nb: &Neighbours<'_>,
    lists: &mut Lists,
    first: usize,
    live: &[bool; W],
    (p, v): (&V3<W>, &V3<W>),
    (rp, rv): (&V3<W>, &V3<W>),
    t: f64,
) -> (V3<W>, [VfMode; W]) {
    debug_assert!(lane_wise(apf));
    // each lane's neighbours, in the grid's visiting order
    lists.js.clear();
    let mut end = [0usize; W];
    for lane in 0..W {
        if live[lane] {
            nb.for_each(first + lane, apf.params.range, |q, w| {
                lists.js.push((*q, *w));
            });
        }
        end[lane] = lists.js.len();
    }
    let start: [usize; W] = std::array::from_fn(|k| if k == 0 { 0 } else { end[k - 1] });
    let most = (0..W).map(|k| end[k] - start[k]).max().unwrap_or(0);

    let vf = &apf.params.virtual_force;
    let keep_right = vf.rule == VirtualForceRule::KeepRight;
    let attract = attraction(apf, p, v, rp, rv);
    let mut term = V3::zero();
    let mut lateral = M::from_fn(|_| false);
    for slot in 0..most {
        // the slot-th neighbour of each lane that has one; the others repeat their own
        // state, whose terms are computed and dropped
        let on = M::from_fn(|k| start[k] + slot < end[k]);
        let (mut q, mut w) = (*p, *v);
        for k in 0..W {
            if start[k] + slot < end[k] {
                let (qj, wj) = &lists.js[start[k] + slot];
                q.set_lane(k, qj);
                w.set_lane(k, wj);
            }
        }
        let push = pair_push(apf, p, &q);
        if keep_right {
            let iota = if vf.enabled {
                let iota = keep_right_lateral(p, v, &attract, &q, &w, &push, vf.gate);
                let zero = iota.x.eq(F::zero()).and(iota.y.eq(F::zero()));
                let nonzero = zero.and(iota.z.eq(F::zero())).invert();
                lateral = lateral.or(on.and(nonzero));
                iota
            } else {
                V3::zero()
            };
            term = V3::select(on, &term.plus(&push.plus(&iota)), &term);
        } else {
            term = V3::select(on, &term.plus(&push), &term);
        }
    }

    let obstacle = obstacle_push(apf, p, t);
    let modes = std::array::from_fn(|k| {
        if !live[k] {
            return VfMode::default();
        }
        let (pk, vk) = (p.lane(k), v.lane(k));
        if keep_right {
            let ak = attract.lane(k);
            VfMode {
                inter: lateral.lane(k),
                obstacle: apf.triggers(&vk, &ak, &obstacle.lane(k), vf.beta_deg),
            }
        } else {
            let r = crate::reference::RefPoint {
                p: rp.lane(k),
                v: rv.lane(k),
                a: Vec3::zeros(),
            };
            apf.mode(&pk, &vk, &r, &term.lane(k), &obstacle.lane(k))
        }
    });
    (term, modes)
}

/// ς_ij of every lane (`Apf::pair_push`): zero beyond R_ς and for coincident points.
#[inline(always)]
fn pair_push<const W: usize>(apf: &Apf, p: &V3<W>, q: &V3<W>) -> V3<W> {
    let d = p.minus(q);
    let n = d.norm();
    // the scalar code returns zero for n ≥ R_ς and n = 0 (a NaN distance is not caught)
    let keep = n
        .lt(F::splat(apf.params.range))
        .or(n.is_nan())
        .and(n.eq(F::zero()).invert());
    V3::select(keep, &d.scale(magnitude(apf, n) / n), &V3::zero())
}

/// nalgebra's `norm()`: √(x² + y² + z²), unscaled (`keep_right` uses it).
#[inline(always)]
fn plain_norm<const W: usize>(a: &V3<W>) -> F<W> {
    a.dot(a).sqrt()
}

/// nalgebra's `normalize()`: each component divided by the norm.
#[inline(always)]
fn normalize<const W: usize>(a: &V3<W>) -> V3<W> {
    let n = plain_norm(a);
    V3::new(a.x / n, a.y / n, a.z / n)
}

/// ι_ij (`keep_right::lateral`, K1–K3) of every lane.
#[inline(always)]
fn keep_right_lateral<const W: usize>(
    p: &V3<W>,
    v: &V3<W>,
    attract: &V3<W>,
    q: &V3<W>,
    w: &V3<W>,
    push: &V3<W>,
    gate: Gate,
) -> V3<W> {
    let towards = q.minus(p);
    let n = plain_norm(push);
    let tn = plain_norm(&towards);
    let none = n.eq(F::zero()).or(tn.eq(F::zero()));
    let closing = p.minus(q).dot(&v.minus(w)).lt(F::zero());
    let pressing = attract.dot(&towards).gt(F::zero());
    let open = match gate {
        Gate::Pressing => closing.or(pressing),
        Gate::Always => M::from_fn(|_| true),
    };
    // K1 (`keep_right::right_of`): towards × ẑ, or towards × x̂ straight above or below
    let r = towards.cross(&V3::splat(&Vec3::z()));
    let use_z = plain_norm(&r).gt(F::splat(1e-9) * tn);
    let right = V3::select(
        use_z,
        &normalize(&r),
        &normalize(&towards.cross(&V3::splat(&Vec3::x()))),
    );
    V3::select(none.invert().and(open), &right.scale(n), &V3::zero())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::{ApfParams, NeighbourGrid, Obstacle};
    use crate::reference::RefPoint;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Lane-wise interaction equals `Apf::interaction` bit for bit for every rule but
    /// cbf, both gates, the virtual force on and off, dense and sparse neighbourhoods
    /// (lanes with 0 to many neighbours), dead lanes, coincident agents and agents straight
    /// above each other.
    #[test]
    fn lane_interaction_is_the_scalar_interaction_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let rules = [
            VirtualForceRule::Paper,
            VirtualForceRule::HeadOn,
            VirtualForceRule::Detour,
            VirtualForceRule::KeepRight,
        ];
        let obstacles = vec![Obstacle::sphere([0.0, 0.0, 0.0], 1.0)];
        let mut checked = [0usize; 2];
        for (r, rule) in rules.iter().enumerate() {
            for (enabled, gate) in [
                (true, Gate::Pressing),
                (true, Gate::Always),
                (false, Gate::Pressing),
            ] {
                let mut params = ApfParams::default();
                params.virtual_force.rule = *rule;
                params.virtual_force.enabled = enabled;
                params.virtual_force.gate = gate;
                params.attraction_limit = (r % 2 == 0).then_some(1.5);
                let apf = Apf::new(params, obstacles.clone());
                for spread in [3.0, 8.0, 20.0] {
                    let n = 40;
                    let mut ps: Vec<Vec3> = (0..n)
                        .map(|_| {
                            Vec3::new(
                                rng.random_range(-spread..spread),
                                rng.random_range(-spread..spread),
                                rng.random_range(-spread..spread) * 0.3,
                            )
                        })
                        .collect();
                    // coincident and vertically stacked agents
                    ps[5] = ps[4];
                    ps[7] = ps[6] + Vec3::new(0.0, 0.0, 1.0);
                    let vs: Vec<Vec3> = (0..n)
                        .map(|_| Vec3::new(rng.random_range(-1.0..1.0), 0.3, -0.2))
                        .collect();
                    let refs: Vec<RefPoint> = ps
                        .iter()
                        .map(|p| RefPoint {
                            p: p + Vec3::new(rng.random_range(-3.0..3.0), 1.0, 0.0),
                            v: Vec3::new(rng.random_range(-1.0..1.0), 0.5, 0.0),
                            a: Vec3::zeros(),
                        })
                        .collect();
                    let mut grid = NeighbourGrid::new();
                    grid.build(&ps, apf.params.range);
                    let nb = Neighbours {
                        p: &ps,
                        v: &vs,
                        grid: &grid,
                        received: None,
                    };
                    let mut lists = Lists::default();
                    for first in (0..n).step_by(8) {
                        let live: [bool; 8] = std::array::from_fn(|k| (first + k) % 9 != 3);
                        let mut lanes = [V3::<8>::zero(); 4];
                        for k in 0..8 {
                            let i = first + k;
                            for (x, y) in lanes
                                .iter_mut()
                                .zip([&ps[i], &vs[i], &refs[i].p, &refs[i].v])
                            {
                                x.set_lane(k, y);
                            }
                        }
                        let (term, modes) = interaction(
                            &apf,
                            &nb,
                            &mut lists,
                            first,
                            &live,
                            (&lanes[0], &lanes[1]),
                            (&lanes[2], &lanes[3]),
                            0.0,
                        );
                        for k in (0..8).filter(|&k| live[k]) {
                            let i = first + k;
                            let (want, mode) =
                                apf.interaction(i, &ps[i], &vs[i], &refs[i], &nb, 0.0);
                            let got = term.lane(k);
                            for a in 0..3 {
                                assert_eq!(
                                    got[a].to_bits(),
                                    want[a].to_bits(),
                                    "{rule:?} agent {i}: {got:?} vs {want:?}"
                                );
                            }
                            assert_eq!(modes[k], mode, "{rule:?} agent {i}");
                            checked[usize::from(want != Vec3::zeros())] += 1;
                        }
                    }
                }
            }
        }
        // both empty and non-empty neighbourhoods were compared
        assert!(checked[0] > 50 && checked[1] > 200, "{checked:?}");
    }
}
