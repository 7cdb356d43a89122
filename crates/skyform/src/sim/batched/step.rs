//! One block of `W` agents (W = 8; 4, 2, 1 only for the agents a world's count leaves
//! over when [`super::Batched::set_max_width`] asks for lanes there too): the control
//! chain ([`evaluate_block`]) and one RK4 step ([`advance_block`]) in structure-of-arrays
//! lanes. Every lane is computed on its own, so an agent's bits do
//! not depend on the block it is in. What is not lane-wise — the reference, the
//! neighbour-grid query (its pair sums are lane-wise, [`super::neighbours`]), the CBF
//! rule's QP, the disturbance, thrust extraction (asin, atan2), the divergence checks and
//! the samples — runs per lane through the scalar code itself, so both kernels share it.

use super::neighbours;
use super::plant::{ActLanes, LanePlant};
use super::Batched;
use crate::control::filter;
use crate::control::{extract, MAX_LAW_STATES};
use crate::math::lanes::{F, V3};
use crate::math::Vec3;
use crate::planner::field;
use crate::planner::VfMode;
use crate::plant::{Actuation, Kinematics};
use crate::reference::RefPoint;
use crate::sim::agent::{
    check_desired, check_kinematics, check_limits, non_finite, plan_agent, v3, Held, Layout,
};
use crate::sim::{Divergence, Sample, WorldSetup};

/// What the block needs of the world.
pub(in crate::sim) struct Ctx<'a> {
    pub(in crate::sim) kernel: &'a Batched,
    pub(in crate::sim) setup: &'a WorldSetup,
    pub(in crate::sim) layout: Layout,
    pub(in crate::sim) nodes: usize,
    pub(in crate::sim) t: f64,
}

/// The agents' slices of one block during evaluation.
pub(in crate::sim) struct EvalBlock<'a> {
    /// index of the block's first agent
    pub(in crate::sim) first: usize,
    pub(in crate::sim) xs: &'a [f64],
    pub(in crate::sim) held: &'a mut [Held],
    pub(in crate::sim) drive: &'a mut [f64],
    pub(in crate::sim) samples: &'a mut [Sample],
}

/// Stage buffers of one block width, reused across blocks by a thread (no zeroing per
/// step).
pub(in crate::sim) struct Stage<const W: usize> {
    x: Vec<F<W>>,
    k: [Vec<F<W>>; 4],
    tmp: Vec<F<W>>,
    drive: Vec<F<W>>,
    lists: neighbours::Lists,
}

impl<const W: usize> Stage<W> {
    fn new(dim: usize, nodes: usize) -> Self {
        let v = |n| vec![F::zero(); n];
        Self {
            x: v(dim),
            k: [v(dim), v(dim), v(dim), v(dim)],
            tmp: v(dim),
            drive: v(nodes),
            lists: Default::default(),
        }
    }

    /// Loads the block's states (`W` agents of `dim` entries, one after the other).
    #[inline(always)]
    fn load(&mut self, xs: &[f64], dim: usize) {
        for (lane, xa) in xs.chunks_exact(dim).enumerate() {
            for (x, v) in self.x.iter_mut().zip(xa) {
                x.0[lane] = *v;
            }
        }
    }
}

/// A thread's buffers: the stage buffers of every block width, and the scalar kernel's
/// scratch for the agents outside full blocks.
pub(in crate::sim) struct Buffers {
    pub(super) w8: Stage<8>,
    pub(super) w4: Stage<4>,
    pub(super) w2: Stage<2>,
    pub(super) w1: Stage<1>,
    pub(super) scratch: crate::sim::Scratch,
}

impl Buffers {
    /// Buffers for agents of `dim` state entries and `nodes` RBF weights.
    pub(in crate::sim) fn new(dim: usize, nodes: usize) -> Self {
        Self {
            w8: Stage::new(dim, nodes),
            w4: Stage::new(dim, nodes),
            w2: Stage::new(dim, nodes),
            w1: Stage::new(dim, nodes),
            scratch: crate::sim::Scratch::new(dim),
        }
    }
}

/// The control chain of one block of `W` agents (`agent::evaluate_agent`, lane-wise).
/// Returns the divergence of its lowest agent, if any.
#[inline(always)]
pub(super) fn evaluate_block<const W: usize>(
    cx: &Ctx<'_>,
    buf: &mut Stage<W>,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>,
) -> Option<Divergence> {
    let (setup, l, kn) = (cx.setup, cx.layout, cx.kernel);
    let c = &setup.controller;
    debug_assert_eq!(b.held.len(), W);
    buf.load(b.xs, l.dim);
    let Stage {
        x,
        drive: drv,
        lists,
        ..
    } = buf;
    let x = &*x;
    let kl = kn.plant.kinematics(&x[..l.filter]);
    let mut dead: [Option<(&'static str, f64)>; W] = [None; W];
    let mut kin = [Kinematics::at_rest(Vec3::zeros()); W];
    let mut reference = [RefPoint {
        p: Vec3::zeros(),
        v: Vec3::zeros(),
        a: Vec3::zeros(),
    }; W];
    let mut planned = [(reference[0], Vec3::zeros(), VfMode::default()); W];
    // the planner's neighbour sums in lanes (all rules but cbf), else per lane
    let lane_planner = setup
        .planner
        .as_ref()
        .filter(|apf| neighbours::lane_wise(apf));
    for lane in 0..W {
        let i = b.first + lane;
        kin[lane] = kl.lane(lane);
        dead[lane] = check_kinematics(&kin[lane]);
        if dead[lane].is_none() {
            reference[lane] = setup.agents[i].reference_at(cx.t);
            if lane_planner.is_none() {
                let xi = &b.xs[lane * l.dim..(lane + 1) * l.dim];
                planned[lane] = plan_agent(setup, l, nbr, i, cx.t, xi, &reference[lane], None);
                dead[lane] = check_desired(&planned[lane].0);
            }
        }
    }
    if let Some(apf) = lane_planner {
        let live: [bool; W] = std::array::from_fn(|k| dead[k].is_none());
        let (pp, pv) = (V3::at(x, l.plan), V3::at(x, l.plan + 3));
        let (mut rp, mut rv) = (V3::zero(), V3::zero());
        for (lane, r) in reference.iter().enumerate() {
            rp.set_lane(lane, &r.p);
            rv.set_lane(lane, &r.v);
        }
        let (term, modes) = neighbours::interaction(
            apf,
            nbr,
            lists,
            b.first,
            &live,
            (&pp, &pv),
            (&rp, &rv),
            cx.t,
        );
        let a = field::gamma(apf, (&pp, &pv), (&rp, &rv), &term, &modes, cx.t);
        for lane in (0..W).filter(|&k| live[k]) {
            let desired = RefPoint {
                p: pp.lane(lane),
                v: pv.lane(lane),
                a: a.lane(lane),
            };
            planned[lane] = (desired, term.lane(lane), modes[lane]);
            dead[lane] = check_desired(&desired);
        }
    }
    let (mut dp, mut dv, mut da) = (V3::zero(), V3::zero(), V3::zero());
    for (lane, (d, _, _)) in planned.iter().enumerate() {
        dp.set_lane(lane, &d.p);
        dv.set_lane(lane, &d.v);
        da.set_lane(lane, &d.a);
    }

    // position loop + estimator (eq 24–35)
    let vel = kl.velocity;
    let surface = kn
        .position
        .manifold
        .sliding(kl.position.minus(&dp), vel.minus(&dv));
    let f_hat = match &kn.rbf {
        Some(net) => {
            let input = net.input_of(&surface.e, &surface.e_dot, &surface.s, 2);
            net.estimate_of(&input, surface.s.z, &x[l.weights..l.ctrl], drv)
        }
        None => F::zero(),
    };
    let f_hat = V3::new(F::zero(), F::zero(), f_hat);
    let u = kn.position.control(&kn.model, &surface, &vel, &da, &f_hat);

    // thrust and desired attitude (eq 11–12), per lane
    let mut cmds = [None; W];
    let mut ad = V3::zero();
    for lane in 0..W {
        if dead[lane].is_none() {
            let ui = u.lane(lane);
            if let Some(bad) = non_finite(&ui) {
                dead[lane] = Some(("thrust acceleration U", bad));
            } else {
                let cmd = extract(&ui, c.yaw_d, kn.model.mass, &c.guard);
                if cmd.thrust == 0.0 {
                    dead[lane] = Some((
                        "thrust command T (U = 0 leaves the attitude undefined)",
                        0.0,
                    ));
                }
                ad.set_lane(lane, &cmd.attitude);
                cmds[lane] = Some(cmd);
            }
        }
    }

    // command filter and attitude loop (eq 46–53)
    let xf = V3::at(x, l.filter);
    let vf = V3::at(x, l.filter + 3);
    let a_ddot = filter::accel(kn.omega, &ad, &xf, &vf);
    let att = kn
        .attitude
        .manifold
        .sliding(kl.attitude.minus(&xf), kl.attitude_rate.minus(&vf));
    let tau = kn.attitude.control(&att, &a_ddot);

    let mut first_dead = None;
    for lane in 0..W {
        let i = b.first + lane;
        let diverged = |(quantity, value): (&str, f64)| Divergence {
            t: cx.t,
            agent: i,
            quantity: quantity.to_string(),
            value,
        };
        if let Some(d) = dead[lane] {
            first_dead = first_dead.or(Some(diverged(d)));
            continue;
        }
        let cmd = cmds[lane].expect("a live lane has a command");
        let (thrust, tau) = (cmd.thrust, tau.lane(lane));
        let e = surface.e.lane(lane);
        let k = &kin[lane];
        let check = if !thrust.is_finite() {
            Some(("thrust command T", thrust))
        } else if let Some(bad) = non_finite(&tau) {
            Some(("attitude command tau", bad))
        } else {
            check_limits(&setup.limits, &e, k)
        };
        if let Some(d) = check {
            first_dead = first_dead.or(Some(diverged(d)));
            continue;
        }
        let xi = &b.xs[lane * l.dim..(lane + 1) * l.dim];
        let (desired, inter_push, mode) = planned[lane];
        let command = Actuation::new(thrust, tau);
        // the paper's model holds the command itself (`Plant::hold`'s default): no call
        let act = match kn.plant {
            LanePlant::Paper(_) => command,
            LanePlant::Rigid(_) => setup.plant.hold(&xi[..l.filter], &command),
        };
        b.held[lane] = Held {
            act,
            attitude_cmd: cmd.attitude,
            inter_push,
            mode,
            gamma: None,
            law_rates: [0.0; MAX_LAW_STATES],
            wake: None,
            anchor: crate::sim::Anchor::Curve,
        };
        for (j, d) in b.drive[lane * cx.nodes.max(1)..]
            .iter_mut()
            .take(cx.nodes)
            .enumerate()
        {
            *d = drv[j].0[lane];
        }
        let weights = &xi[l.weights..l.ctrl];
        b.samples[lane] = Sample {
            agent: i,
            kin: *k,
            reference: reference[lane],
            desired,
            e,
            s: surface.s.lane(lane),
            u: u.lane(lane),
            thrust,
            attitude_cmd: cmd.attitude,
            attitude_ref: v3(xi, l.filter),
            attitude_err: att.e.lane(lane),
            tau,
            disturbance: setup.agents[i].disturbance.eval(cx.t, k),
            f_hat: f_hat.lane(lane),
            weight_max: weights.iter().fold(0.0f64, |m, w| m.max(w.abs())),
            guarded: cmd.guarded,
            rotor_demand: act.rotor_demand,
            rotor_clamped: act.rotor_clamped,
            infeasible: cmd.infeasible,
            vf: mode,
        };
    }
    first_dead
}

/// The held commands of a block in lanes.
struct HeldLanes<'a, const W: usize> {
    held: &'a [Held],
    first: usize,
    act: ActLanes<W>,
    cmd: V3<W>,
    inter_push: V3<W>,
    modes: [VfMode; W],
    /// some lane has Γ from outside ([`crate::sim::External::Gamma`])
    external_gamma: bool,
    disturbed: bool,
    /// some lane's disturbance depends on the state (quadratic drag), not on t alone
    disturbance_reads_state: bool,
    /// the held downwash accelerations (docs/model.md §17.2), 0 in a lane without one
    wake: Option<F<W>>,
}

/// The derivative of one block's state (`agent::advance_agent`'s closure, lane-wise).
/// The filter and plan parts are read as fixed-size arrays, so their offsets cost no
/// bounds checks.
#[inline(always)]
fn derivative<const W: usize>(
    cx: &Ctx<'_>,
    h: &HeldLanes<'_, W>,
    drive: &[F<W>],
    ts: f64,
    x: &[F<W>],
    dx: &mut [F<W>],
) {
    let (setup, l, kn) = (cx.setup, cx.layout, cx.kernel);
    let (xp, xr) = x.split_at(l.filter);
    let (dxp, dxr) = dx.split_at_mut(l.filter);
    let (xc, xw) = xr.split_at(12);
    let (dxc, dxw) = dxr.split_at_mut(12);
    let xc: &[F<W>; 12] = xc.try_into().expect("filter and plan: 12 entries");
    let dxc: &mut [F<W>; 12] = dxc.try_into().expect("filter and plan: 12 entries");
    let mut fe = V3::zero();
    if h.disturbed {
        // a disturbance of t alone ignores the kinematics: none are extracted for it
        let kl = h.disturbance_reads_state.then(|| kn.plant.kinematics(xp));
        let rest = Kinematics::at_rest(Vec3::zeros());
        for lane in 0..W {
            let d = &setup.agents[h.first + lane].disturbance;
            if !d.is_none() {
                let k = kl.as_ref().map_or(rest, |kl| kl.lane(lane));
                fe.set_lane(lane, &d.eval(ts, &k));
            }
        }
    }
    if let Some(w) = &h.wake {
        fe.z = fe.z + *w;
    }
    kn.plant.derivative(xp, &h.act, &fe, dxp);
    let xf = V3::at(xc, 0);
    let vf = V3::at(xc, 3);
    vf.put(dxc, 0);
    filter::accel(kn.omega, &h.cmd, &xf, &vf).put(dxc, 3);
    match &setup.planner {
        Some(apf) => {
            let p = V3::at(xc, 6);
            let v = V3::at(xc, 9);
            let (mut rp, mut rv) = (V3::zero(), V3::zero());
            for lane in 0..W {
                let r = setup.agents[h.first + lane].reference_at(ts);
                rp.set_lane(lane, &r.p);
                rv.set_lane(lane, &r.v);
            }
            let mut g = field::gamma(apf, (&p, &v), (&rp, &rv), &h.inter_push, &h.modes, ts);
            if h.external_gamma {
                for lane in 0..W {
                    if let Some(e) = h.held[lane].gamma {
                        g.set_lane(lane, &e);
                    }
                }
            }
            v.put(dxc, 6);
            g.put(dxc, 9);
        }
        None => dxc[6..].fill(F::zero()),
    }
    if let Some(net) = &kn.rbf {
        net.weight_rate_of(drive, xw, dxw);
    }
}

/// One RK4 step of one block of `W` agents (`agent::advance_agent` with
/// `rk4::rk4_step`, lane-wise).
#[inline(always)]
pub(super) fn advance_block<const W: usize>(
    cx: &Ctx<'_>,
    buf: &mut Stage<W>,
    first: usize,
    xs: &mut [f64],
    held: &[Held],
    drive: &[f64],
) {
    let setup = cx.setup;
    debug_assert_eq!(held.len(), W);
    let dim = cx.layout.dim;
    let stride = cx.nodes.max(1);
    let mut h = HeldLanes {
        held,
        first,
        act: ActLanes::gather(|k| held[k].act),
        cmd: V3::zero(),
        inter_push: V3::zero(),
        modes: std::array::from_fn(|k| held[k].mode),
        external_gamma: held.iter().any(|h| h.gamma.is_some()),
        disturbed: (0..W).any(|a| !setup.agents[first + a].disturbance.is_none()),
        disturbance_reads_state: (0..W).any(|a| setup.agents[first + a].disturbance.reads_state()),
        wake: held
            .iter()
            .any(|h| h.wake.is_some())
            .then(|| F(std::array::from_fn(|k| held[k].wake.unwrap_or(0.0)))),
    };
    for (lane, hl) in held.iter().enumerate() {
        h.cmd.set_lane(lane, &hl.attitude_cmd);
        h.inter_push.set_lane(lane, &hl.inter_push);
    }
    buf.load(xs, dim);
    let Stage {
        x,
        k,
        tmp,
        drive: d,
        ..
    } = buf;
    for (j, d) in d.iter_mut().enumerate() {
        for lane in 0..W {
            d.0[lane] = drive[lane * stride + j];
        }
    }
    // rk4::rk4_step, lane-wise; the stages in a loop, so the derivative is compiled once
    let dt = setup.dt;
    let t = cx.t;
    let h2 = dt / 2.0;
    let times = [t, t + h2, t + h2, t + dt];
    let steps = [h2, h2, dt];
    for s in 0..4 {
        let input: &[F<W>] = if s == 0 { x } else { tmp };
        derivative(cx, &h, d, times[s], input, &mut k[s]);
        if s < 3 {
            for ((t, x), k) in tmp.iter_mut().zip(x.iter()).zip(&k[s]) {
                *t = *x + steps[s] * *k;
            }
        }
    }
    let [k1, k2, k3, k4] = k;
    for (((x, k1), (k2, k3)), k4) in x
        .iter_mut()
        .zip(k1.iter())
        .zip(k2.iter().zip(k3.iter()))
        .zip(k4.iter())
    {
        *x = *x + dt / 6.0 * (*k1 + 2.0 * *k2 + 2.0 * *k3 + *k4);
    }
    for (lane, xa) in xs.chunks_exact_mut(dim).enumerate() {
        for (v, x) in xa.iter_mut().zip(x.iter()) {
            *v = x.0[lane];
        }
    }
}
