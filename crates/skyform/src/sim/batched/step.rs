//! One block of up to [`L`] agents: the control chain ([`evaluate_block`]) and one RK4 step
//! ([`advance_block`]) in structure-of-arrays lanes. Lanes past the last agent of a short
//! block repeat its first agent and are never written back. What is not lane-wise — the
//! reference, the planner's neighbour sums, the disturbance, thrust extraction (asin,
//! atan2), the divergence checks and the samples — runs per lane through the scalar
//! code itself, so both kernels share it.

use super::lanes::{F, L, V3};
use super::laws::{attitude_control, filter_accel, position_control};
use super::Batched;
use crate::control::extract;
use crate::estimator::rbf::MAX_NODES;
use crate::math::Vec3;
use crate::plant::{Actuation, Kinematics};
use crate::reference::RefPoint;
use crate::sim::world::{
    check_desired, check_kinematics, check_limits, non_finite, plan_agent, v3, Held, Layout,
};
use crate::sim::{Divergence, Sample, WorldSetup};

fn kinematics(x: &[F], lane: usize) -> Kinematics {
    let c = |i: usize| Vec3::new(x[i].0[lane], x[i + 1].0[lane], x[i + 2].0[lane]);
    Kinematics {
        position: c(0),
        velocity: c(3),
        attitude: c(6),
        attitude_rate: c(9),
    }
}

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

/// The control chain of one block (`world::evaluate_agent`, lane-wise). Returns the
/// divergence of its lowest agent, if any.
#[inline(always)]
pub(in crate::sim) fn evaluate_block(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>,
) -> Option<Divergence> {
    let (setup, l, kn) = (cx.setup, cx.layout, cx.kernel);
    let c = &setup.controller;
    let nb = b.held.len();
    let x = &mut buf.x;
    for lane in 0..L {
        let a = if lane < nb { lane } else { 0 };
        for (k, v) in b.xs[a * l.dim..(a + 1) * l.dim].iter().enumerate() {
            x[k].0[lane] = *v;
        }
    }
    let x = &*x;
    let mut dead: [Option<(&'static str, f64)>; L] = [None; L];
    let mut kin = [Kinematics::at_rest(Vec3::zeros()); L];
    let mut reference = [RefPoint {
        p: Vec3::zeros(),
        v: Vec3::zeros(),
        a: Vec3::zeros(),
    }; L];
    let mut planned = [(reference[0], Vec3::zeros(), Default::default()); L];
    let (mut dp, mut dv, mut da) = (V3::zero(), V3::zero(), V3::zero());
    for lane in 0..L {
        let a = if lane < nb { lane } else { 0 };
        if lane < nb {
            let i = b.first + a;
            kin[lane] = kinematics(x, lane);
            dead[lane] = check_kinematics(&kin[lane]);
            if dead[lane].is_none() {
                reference[lane] = setup.agents[i].reference_at(cx.t);
                let xi = &b.xs[a * l.dim..(a + 1) * l.dim];
                planned[lane] = plan_agent(setup, l, nbr, i, xi, &reference[lane], None);
                dead[lane] = check_desired(&planned[lane].0);
            }
        } else {
            (kin[lane], reference[lane], planned[lane]) = (kin[0], reference[0], planned[0]);
        }
        let d = &planned[lane].0;
        dp.set_lane(lane, &d.p);
        dv.set_lane(lane, &d.v);
        da.set_lane(lane, &d.a);
    }

    // position loop + estimator (eq 24–35)
    let pos = V3::at(x, 0);
    let vel = V3::at(x, 3);
    let surface = kn.position.surface(pos.minus(&dp), vel.minus(&dv));
    let mut drv = [F::zero(); MAX_NODES];
    let f_hat = match &kn.rbf {
        Some(net) => net.estimate(&surface, &x[l.weights..l.dim], &mut drv),
        None => F::zero(),
    };
    let u = position_control(
        &kn.position,
        &kn.position_gains,
        &kn.model,
        &surface,
        &vel,
        &da,
        f_hat,
    );

    // thrust and desired attitude (eq 11–12), per lane
    let mut cmds = [None; L];
    let mut ad = V3::zero();
    for lane in 0..L {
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
    let a_ddot = filter_accel(kn.omega, &ad, &xf, &vf);
    let att = kn
        .attitude
        .surface(V3::at(x, 6).minus(&xf), V3::at(x, 9).minus(&vf));
    let tau = attitude_control(&kn.attitude, &att, &a_ddot);

    let mut first_dead = None;
    for lane in 0..nb {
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
        let act = setup
            .plant
            .hold(&xi[..l.filter], &Actuation::new(thrust, tau));
        b.held[lane] = Held {
            act,
            attitude_cmd: cmd.attitude,
            inter_push,
            mode,
            gamma: None,
        };
        for (j, d) in b.drive[lane * cx.nodes.max(1)..]
            .iter_mut()
            .take(cx.nodes)
            .enumerate()
        {
            *d = drv[j].0[lane];
        }
        let weights = &xi[l.weights..l.dim];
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
            f_hat: Vec3::new(0.0, 0.0, f_hat.0[lane]),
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

/// Stage buffers of one block, reused across blocks by a thread (no zeroing per step).
pub(in crate::sim) struct Buffers {
    x: Vec<F>,
    k: [Vec<F>; 4],
    tmp: Vec<F>,
}

impl Buffers {
    /// Buffers for agents of `dim` state entries.
    pub(in crate::sim) fn new(dim: usize) -> Self {
        let v = || vec![F::zero(); dim];
        Self {
            x: v(),
            k: [v(), v(), v(), v()],
            tmp: v(),
        }
    }
}

/// The held commands of a block in lanes.
struct HeldLanes<'a> {
    held: &'a [Held],
    first: usize,
    thrust: F,
    tau: V3,
    cmd: V3,
    drive: [F; MAX_NODES],
    disturbed: bool,
}

/// The derivative of one block's state (`world::advance_agent`'s closure, lane-wise).
#[inline(always)]
fn derivative(cx: &Ctx<'_>, h: &HeldLanes<'_>, ts: f64, x: &[F], dx: &mut [F]) {
    let (setup, l, kn) = (cx.setup, cx.layout, cx.kernel);
    let nb = h.held.len();
    let vel = V3::at(x, 3);
    let mut fe = V3::zero();
    if h.disturbed {
        for lane in 0..nb {
            let d = &setup.agents[h.first + lane].disturbance;
            if !d.is_none() {
                fe.set_lane(lane, &d.eval(ts, &kinematics(x, lane)));
            }
        }
    }
    let acc = kn.plant.acceleration(&vel, &V3::at(x, 6), h.thrust, &fe);
    vel.put(dx, 0);
    acc.put(dx, 3);
    V3::at(x, 9).put(dx, 6);
    h.tau.put(dx, 9);
    let xf = V3::at(x, l.filter);
    let vf = V3::at(x, l.filter + 3);
    vf.put(dx, l.filter);
    filter_accel(kn.omega, &h.cmd, &xf, &vf).put(dx, l.filter + 3);
    match &setup.planner {
        Some(apf) => {
            let (mut pv, mut pa) = (V3::zero(), V3::zero());
            for lane in 0..L {
                let a = if lane < nb { lane } else { 0 };
                let held = &h.held[a];
                let agent = &setup.agents[h.first + a];
                let p = V3::at(x, l.plan).lane(lane);
                let v = V3::at(x, l.plan + 3).lane(lane);
                let acc = held.gamma.unwrap_or_else(|| {
                    apf.acceleration(&p, &v, &agent.reference_at(ts), &held.inter_push, held.mode)
                });
                pv.set_lane(lane, &v);
                pa.set_lane(lane, &acc);
            }
            pv.put(dx, l.plan);
            pa.put(dx, l.plan + 3);
        }
        None => dx[l.plan..l.plan + 6].fill(F::zero()),
    }
    if let Some(net) = &kn.rbf {
        net.weight_rate(&h.drive, &x[l.weights..l.dim], &mut dx[l.weights..l.dim]);
    }
}

/// One RK4 step of one block (`world::advance_agent` with `rk4::rk4_step`, lane-wise).
#[inline(always)]
pub(in crate::sim) fn advance_block(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    first: usize,
    xs: &mut [f64],
    held: &[Held],
    drive: &[f64],
) {
    let setup = cx.setup;
    let nb = held.len();
    let dim = cx.layout.dim;
    let stride = cx.nodes.max(1);
    let mut h = HeldLanes {
        held,
        first,
        thrust: F::zero(),
        tau: V3::zero(),
        cmd: V3::zero(),
        drive: [F::zero(); MAX_NODES],
        disturbed: (0..nb).any(|a| !setup.agents[first + a].disturbance.is_none()),
    };
    for lane in 0..L {
        let a = if lane < nb { lane } else { 0 };
        let hl = &held[a];
        h.thrust.0[lane] = hl.act.thrust;
        h.tau.set_lane(lane, &hl.act.tau);
        h.cmd.set_lane(lane, &hl.attitude_cmd);
        for (j, d) in h.drive.iter_mut().enumerate().take(cx.nodes) {
            d.0[lane] = drive[a * stride + j];
        }
    }
    let Buffers { x, k, tmp } = buf;
    let [k1, k2, k3, k4] = k;
    for lane in 0..L {
        let a = if lane < nb { lane } else { 0 };
        for (k, v) in xs[a * dim..(a + 1) * dim].iter().enumerate() {
            x[k].0[lane] = *v;
        }
    }
    // rk4::rk4_step, lane-wise
    let dt = setup.dt;
    let t = cx.t;
    let h2 = dt / 2.0;
    derivative(cx, &h, t, x, k1);
    for i in 0..dim {
        tmp[i] = x[i] + h2 * k1[i];
    }
    derivative(cx, &h, t + h2, tmp, k2);
    for i in 0..dim {
        tmp[i] = x[i] + h2 * k2[i];
    }
    derivative(cx, &h, t + h2, tmp, k3);
    for i in 0..dim {
        tmp[i] = x[i] + dt * k3[i];
    }
    derivative(cx, &h, t + dt, tmp, k4);
    for i in 0..dim {
        x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    for lane in 0..nb {
        for (k, v) in xs[lane * dim..(lane + 1) * dim].iter_mut().enumerate() {
            *v = x[k].0[lane];
        }
    }
}
