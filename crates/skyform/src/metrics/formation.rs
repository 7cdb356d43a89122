//! The formation part of the metrics: distances to obstacles (those to other agents are
//! the observer's, through [`super::pairs`]), planned acceleration, progress along the
//! reference, stall and capture clocks and virtual-force activations, one agent at a
//! time ([`formation_step`]).

use super::encounter;
use super::tracking::StepCtx;
use super::Activation;
use crate::math::Vec3;
use crate::planner::{Obstacle, SphereIndex};
use crate::sim::Sample;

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
    if !o.is_static_sphere() {
        // other shapes, and moving ones, by their distance function (§3.14)
        let c = o.center_at(ctx.t);
        let planned = o.distance(planned_p, ctx.t);
        m[0] = m[0].min((p - c).norm());
        m[1] = m[1].min(o.distance(p, ctx.t));
        m[2] = m[2].min(planned);
        return planned < ctx.cfg.pair_range;
    }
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
