//! The formation part of the metrics: distances to obstacles (those to other agents are
//! the observer's, through [`super::pairs`]), planned acceleration, progress along the
//! reference, stall and capture clocks and virtual-force activations, one agent at a time
//! ([`formation_step`], the reference) or eight at a time ([`formation_block`]): there
//! the norms, dot products and per-obstacle distances are computed in lanes and each
//! agent's clocks and events are then advanced from its lane by the same code as
//! [`formation_step`]'s, so the two give the same bits (tested).

use super::encounter;
use super::tracking::StepCtx;
use super::Activation;
use crate::math::Vec3;
use crate::planner::{Obstacle, SphereIndex};
use crate::sim::batched::lanes::{F, M, V3};
use crate::sim::Sample;

/// Agents per block of lanes.
pub(super) const B: usize = 8;

/// One agent's formation accumulators.
#[derive(Debug, Clone, Default)]
pub(super) struct AgentAcc {
    /// per obstacle: min centre distance, min surface distance, min planned surface
    /// distance (one array, so the per-obstacle loop indexes once)
    pub(super) min_obstacle: Vec<[f64; 3]>,
    pub(super) min_agent: Option<f64>,
    pub(super) max_gamma: f64,
    pub(super) final_offset: f64,
    pub(super) max_offset: f64,
    pub(super) stall: f64,
    pub(super) longest_stall: f64,
    pub(super) vf_steps: u64,
    pub(super) vf_open: [Option<f64>; 2],
    pub(super) activations: Vec<Activation>,
    pub(super) capture: encounter::CaptureClock,
    pub(super) track: encounter::Track,
    pub(super) path: f64,
    pub(super) ref_path: f64,
    pub(super) last_p: Option<(Vec3, Vec3)>,
}

/// The formation context of one step (read-only, shared by the agents).
pub(super) struct Formation<'a> {
    pub(super) obstacles: &'a [Obstacle],
    pub(super) index: Option<&'a SphereIndex>,
    pub(super) positions: &'a [Vec3],
}

/// What one agent's step reads besides its sample: nalgebra's norms and dot products of
/// its planned, reference and flown states.
#[derive(Debug, Clone, Copy)]
struct Measures {
    /// ‖ξ̈_d‖
    gamma: f64,
    /// ‖ξ_d − ξ_r‖
    offset: f64,
    /// ‖ξ̇_r‖
    speed: f64,
    /// ξ̇_d · ξ̇_r
    along: f64,
    /// (ξ_r − ξ_d) · ξ̇_r
    lag: f64,
    /// ‖P − P_prev‖ and ‖ξ_r − ξ_r,prev‖ (0 at the first step)
    path_step: f64,
    ref_step: f64,
}

/// Distances to obstacles, planned acceleration, progress along the reference and
/// virtual-force activations of agent `i` (the reference for [`formation_block`]).
pub(super) fn formation_step(
    acc: &mut AgentAcc,
    i: usize,
    s: &Sample,
    f: &Formation<'_>,
    ctx: &StepCtx,
) {
    let p = f.positions[i];
    let near_obstacle = match f.index {
        Some(idx) => indexed_obstacles(acc, &p, s, f.obstacles, idx, ctx),
        None => {
            let mut near = false;
            for (k, o) in f.obstacles.iter().enumerate() {
                near |= visit_obstacle(&mut acc.min_obstacle[k], o, &p, &s.desired.p, ctx);
            }
            near
        }
    };
    let (path_step, ref_step) = match acc.last_p {
        Some((lp, lr)) => ((p - lp).norm(), (s.reference.p - lr).norm()),
        None => (0.0, 0.0),
    };
    let m = Measures {
        gamma: s.desired.a.norm(),
        offset: (s.desired.p - s.reference.p).norm(),
        speed: s.reference.v.norm(),
        along: s.desired.v.dot(&s.reference.v),
        lag: (s.reference.p - s.desired.p).dot(&s.reference.v),
        path_step,
        ref_step,
    };
    advance(acc, i, s, &p, &m, near_obstacle, ctx);
}

/// Many obstacles: only those whose sphere is within `pair_range` of the flown or the
/// planned position (the two ascending candidate lists, merged). Returns whether the
/// plan is within `pair_range` of one of them.
fn indexed_obstacles(
    acc: &mut AgentAcc,
    p: &Vec3,
    s: &Sample,
    obstacles: &[Obstacle],
    idx: &SphereIndex,
    ctx: &StepCtx,
) -> bool {
    let mut near = false;
    let mut visit = |k: usize| {
        near |= visit_obstacle(
            &mut acc.min_obstacle[k],
            &obstacles[k],
            p,
            &s.desired.p,
            ctx,
        );
    };
    let (a, b) = (idx.candidates(p), idx.candidates(&s.desired.p));
    let (mut x, mut y) = (0, 0);
    while x < a.len() || y < b.len() {
        let k = match (a.get(x), b.get(y)) {
            (Some(u), Some(v)) if u == v => {
                x += 1;
                y += 1;
                *u
            }
            (Some(u), Some(v)) if u < v => {
                x += 1;
                *u
            }
            (Some(u), None) => {
                x += 1;
                *u
            }
            (_, Some(v)) => {
                y += 1;
                *v
            }
            (None, None) => break,
        };
        visit(k as usize);
    }
    near
}

/// One obstacle's minima `m` (centre, surface, planned surface distance) from the flown
/// position `p` and the plan `planned_p`; whether the plan is within `pair_range`.
fn visit_obstacle(
    m: &mut [f64; 3],
    o: &Obstacle,
    p: &Vec3,
    planned_p: &Vec3,
    ctx: &StepCtx,
) -> bool {
    let c = Vec3::from(o.center);
    let d = (p - c).norm();
    let planned = (planned_p - c).norm() - o.radius;
    m[0] = m[0].min(d);
    m[1] = m[1].min(d - o.radius);
    m[2] = m[2].min(planned);
    planned < ctx.cfg.pair_range
}

/// The clocks, offsets, path and activations of one agent from its measures.
fn advance(
    acc: &mut AgentAcc,
    i: usize,
    s: &Sample,
    p: &Vec3,
    m: &Measures,
    near_obstacle: bool,
    ctx: &StepCtx,
) {
    acc.max_gamma = acc.max_gamma.max(m.gamma);
    let offset = m.offset;
    acc.final_offset = offset;
    acc.max_offset = acc.max_offset.max(offset);
    let speed = m.speed;
    // along-track: a plan waiting *ahead* of its reference is not stuck
    let stalled = speed > 0.0
        && m.along / speed < ctx.cfg.stall_fraction * speed
        && m.lag / speed > ctx.cfg.stall_lag;
    if stalled {
        acc.stall += ctx.dt;
        acc.longest_stall = acc.longest_stall.max(acc.stall);
    } else {
        acc.stall = 0.0;
    }
    let away = offset > ctx.cfg.capture_distance && !stalled && !near_obstacle;
    acc.capture.step(away, ctx.dt);
    acc.track = encounter::Track {
        lag: if speed > 0.0 { m.lag / speed } else { 0.0 },
        speed,
    };
    if acc.last_p.is_some() {
        acc.path += m.path_step;
        acc.ref_path += m.ref_step;
    }
    acc.last_p = Some((*p, s.reference.p));
    for (slot, (on, kind)) in [(s.vf.inter, "inter-agent"), (s.vf.obstacle, "obstacle")]
        .into_iter()
        .enumerate()
    {
        match (on, acc.vf_open[slot]) {
            (true, None) => acc.vf_open[slot] = Some(ctx.t),
            (false, Some(start)) => {
                acc.activations.push(Activation {
                    agent: i,
                    kind,
                    start,
                    end: ctx.t,
                });
                acc.vf_open[slot] = None;
            }
            _ => {}
        }
    }
    if s.vf.any() {
        acc.vf_steps += 1;
    }
}

/// nalgebra's `norm()` in lanes: √(x² + y² + z²).
#[inline(always)]
fn norm(a: &V3) -> F {
    a.dot(a).sqrt()
}

/// [`formation_step`] for the eight agents `first..first + 8` (`accs` and `samples`
/// theirs): the measures and the per-obstacle distances in lanes, each agent's clocks
/// and events from its lane.
pub(super) fn formation_block(
    accs: &mut [AgentAcc],
    first: usize,
    samples: &[Sample],
    f: &Formation<'_>,
    ctx: &StepCtx,
) {
    debug_assert!(accs.len() == B && samples.len() == B);
    let gather = |v: &dyn Fn(&Sample) -> Vec3| {
        let mut out = V3::zero();
        for (k, s) in samples.iter().enumerate() {
            out.set_lane(k, &v(s));
        }
        out
    };
    let mut p = V3::zero();
    for k in 0..B {
        p.set_lane(k, &f.positions[first + k]);
    }
    let dp = gather(&|s| s.desired.p);
    let (rp, rv) = (gather(&|s| s.reference.p), gather(&|s| s.reference.v));
    let mut near = M::from_fn(|_| false);
    match f.index {
        Some(idx) => {
            for (k, (acc, s)) in accs.iter_mut().zip(samples).enumerate() {
                let pk = f.positions[first + k];
                if indexed_obstacles(acc, &pk, s, f.obstacles, idx, ctx) {
                    near = near.or(M::from_fn(|j| j == k));
                }
            }
        }
        None => {
            for (o_k, o) in f.obstacles.iter().enumerate() {
                let c = V3::splat(&Vec3::from(o.center));
                let d = norm(&p.minus(&c));
                let planned = norm(&dp.minus(&c)) - o.radius;
                for (k, acc) in accs.iter_mut().enumerate() {
                    let m = &mut acc.min_obstacle[o_k];
                    m[0] = m[0].min(d.0[k]);
                    m[1] = m[1].min(d.0[k] - o.radius);
                    m[2] = m[2].min(planned.0[k]);
                }
                near = near.or(planned.lt(F::splat(ctx.cfg.pair_range)));
            }
        }
    }
    let mut last_p = p;
    let mut last_r = rp;
    for (k, acc) in accs.iter().enumerate() {
        if let Some((lp, lr)) = acc.last_p {
            last_p.set_lane(k, &lp);
            last_r.set_lane(k, &lr);
        }
    }
    let gamma = norm(&gather(&|s| s.desired.a));
    let offset = norm(&dp.minus(&rp));
    let speed = norm(&rv);
    let along = gather(&|s| s.desired.v).dot(&rv);
    let lag = rp.minus(&dp).dot(&rv);
    let path_step = norm(&p.minus(&last_p));
    let ref_step = norm(&rp.minus(&last_r));
    for (k, (acc, s)) in accs.iter_mut().zip(samples).enumerate() {
        let m = Measures {
            gamma: gamma.0[k],
            offset: offset.0[k],
            speed: speed.0[k],
            along: along.0[k],
            lag: lag.0[k],
            path_step: path_step.0[k],
            ref_step: ref_step.0[k],
        };
        advance(acc, first + k, s, &p.lane(k), &m, near.lane(k), ctx);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::MetricsConfig;
    use crate::planner::VfMode;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// A block in lanes leaves every agent's accumulator as its own scalar step does,
    /// bit for bit (compared through the debug form, which tells −0.0 from 0.0), over
    /// 60 steps with and without the sphere index, plans that stall, wander off and
    /// come back, and virtual forces that switch.
    #[test]
    fn blocks_give_the_scalar_steps_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for count in [6, 80] {
            let obstacles: Vec<Obstacle> = (0..count)
                .map(|k| Obstacle {
                    center: [(k % 10) as f64 * 6.0, 20.0 + (k / 10) as f64 * 6.0, 0.0],
                    radius: 1.5,
                })
                .collect();
            let cfg = MetricsConfig::default();
            let index = (count > 64).then(|| {
                let spheres: Vec<(Vec3, f64)> = obstacles
                    .iter()
                    .map(|o| (Vec3::from(o.center), o.radius + cfg.pair_range))
                    .collect();
                SphereIndex::new(&spheres)
            });
            let fresh = || AgentAcc {
                min_obstacle: vec![[f64::INFINITY; 3]; count],
                ..AgentAcc::default()
            };
            let (mut scalar, mut lanes) = (vec![fresh(); 16], vec![fresh(); 16]);
            let mut stalls = 0;
            for step in 0..60 {
                let t = step as f64 * 0.05;
                let ctx = StepCtx {
                    t,
                    dt: 0.05,
                    cfg,
                    bounds: crate::metrics::Bounds {
                        position: 1.0,
                        attitude: 1.0,
                    },
                };
                let samples: Vec<Sample> = (0..16)
                    .map(|i| {
                        let mut s = crate::sim::blank_sample();
                        let mut r = |a: f64| rng.random_range(-a..a);
                        s.agent = i;
                        s.kin.position = Vec3::new(i as f64 * 4.0 + r(1.0), t * 2.0 + 15.0, r(1.0));
                        s.reference.p = s.kin.position + Vec3::new(r(4.0), r(4.0), 0.0);
                        s.reference.v = if i % 5 == 0 {
                            Vec3::zeros()
                        } else {
                            Vec3::new(0.0, 1.0, 0.0)
                        };
                        s.desired.p = s.kin.position
                            + Vec3::new(r(0.3), -((i % 3) as f64) * r(3.0).abs(), 0.0);
                        s.desired.v = Vec3::new(r(0.5), r(1.0), 0.0);
                        s.desired.a = Vec3::new(r(3.0), r(3.0), r(3.0));
                        s.vf = VfMode {
                            inter: rng.random_bool(0.3),
                            obstacle: rng.random_bool(0.2),
                        };
                        s
                    })
                    .collect();
                let positions: Vec<Vec3> = samples.iter().map(|s| s.kin.position).collect();
                let f = Formation {
                    obstacles: &obstacles,
                    index: index.as_ref(),
                    positions: &positions,
                };
                for (i, (acc, s)) in scalar.iter_mut().zip(&samples).enumerate() {
                    formation_step(acc, i, s, &f, &ctx);
                }
                for (b, (accs, s)) in lanes.chunks_mut(B).zip(samples.chunks(B)).enumerate() {
                    formation_block(accs, b * B, s, &f, &ctx);
                }
                stalls += scalar.iter().filter(|a| a.stall > 0.0).count();
            }
            for (i, (a, b)) in scalar.iter().zip(&lanes).enumerate() {
                assert_eq!(
                    format!("{a:?}"),
                    format!("{b:?}"),
                    "{count} obstacles, agent {i}"
                );
            }
            // what the test is for happened: stalls, activations, finite obstacle minima
            assert!(stalls > 0, "no stall");
            assert!(scalar.iter().any(|a| !a.activations.is_empty()));
            assert!(scalar
                .iter()
                .any(|a| a.min_obstacle.iter().any(|m| m[1].is_finite())));
        }
    }
}
