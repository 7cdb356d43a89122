//! The world: every agent's state vector, the held commands of the current step, and
//! the two phases of a step — [`World::evaluate`] (the control chain, from the state at
//! the start of the step) and [`World::advance`] (one RK4 step under zero-order hold).

use super::batched::{self, Batched, Isa, L};
use super::{Divergence, External, Kernel, Sample, Scratch, WorldSetup};
use crate::control::{
    extract, AttitudeControl, AttitudeLaw, AttitudeTarget, FilterStart, PositionControl,
};
use crate::estimator::rbf::MAX_NODES;
use crate::estimator::RbfNetwork;
use crate::math::Vec3;
use crate::planner::{NeighbourGrid, Neighbours, VfMode};
use crate::plant::{Actuation, Kinematics};
use crate::reference::RefPoint;
use rayon::prelude::*;

/// The commands one agent holds over a step (zero-order hold).
#[derive(Debug, Clone, Copy)]
pub(super) struct Held {
    pub(super) act: Actuation,
    pub(super) attitude_cmd: Vec3,
    pub(super) inter_push: Vec3,
    pub(super) mode: VfMode,
    /// Γ given from outside ([`External::Gamma`]), replacing the planner's.
    pub(super) gamma: Option<Vec3>,
}

impl Default for Held {
    fn default() -> Self {
        Self {
            act: Actuation::new(0.0, Vec3::zeros()),
            attitude_cmd: Vec3::zeros(),
            inter_push: Vec3::zeros(),
            mode: VfMode::default(),
            gamma: None,
        }
    }
}

/// Offsets of the parts of one agent's state vector.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    pub(super) filter: usize,
    pub(super) plan: usize,
    pub(super) weights: usize,
    pub(super) dim: usize,
}

pub(super) fn v3(x: &[f64], i: usize) -> Vec3 {
    Vec3::new(x[i], x[i + 1], x[i + 2])
}

fn put(x: &mut [f64], i: usize, v: &Vec3) {
    x[i..i + 3].copy_from_slice(v.as_slice());
}

/// The simulated world: all agents' states and the held controls of the current step.
pub struct World {
    setup: WorldSetup,
    layout: Layout,
    nodes: usize,
    step: u64,
    state: Vec<f64>,
    held: Vec<Held>,
    /// RBF driving terms, `nodes.max(1)` per agent
    drive: Vec<f64>,
    samples: Vec<Sample>,
    scratch: Scratch,
    planned: Vec<Vec3>,
    planned_v: Vec<Vec3>,
    grid: NeighbourGrid,
    /// Commands supplied from outside the control chain, one per agent (or none).
    external: Vec<External>,
    /// The batched kernel, or why the scalar one runs.
    batched: Result<Batched, &'static str>,
    /// Its stage buffers for serial stepping.
    buffers: batched::Buffers,
}

/// One agent's slice of the world during [`World::evaluate`].
type AgentSlot<'a> = (
    usize,
    ((&'a [f64], &'a mut Held), (&'a mut [f64], &'a mut Sample)),
);

/// One block's slices of the world during a batched [`World::evaluate`].
type BlockSlot<'a> = (
    usize,
    (
        (&'a [f64], &'a mut [Held]),
        (&'a mut [f64], &'a mut [Sample]),
    ),
);

/// Agents below this count are stepped on one thread (parallel overhead dominates).
const PARALLEL_MIN_AGENTS: usize = 64;

/// Worlds below this count step on one thread on the batched kernel, whose blocks of
/// eight leave too few tasks to share in a small world (measured, 2 threads against 1:
/// 100 agents 0.56×, 1 024 agents 1.28×).
const BATCHED_PARALLEL_MIN_AGENTS: usize = 256;

impl World {
    /// Builds the world at t = 0: plants at their initial kinematics, the command filter at
    /// rest at A(0) (moved to A_d(0) by the first [`World::evaluate`] when
    /// `filter.start = "command"`), planned state at ξ_r(0) with zero velocity, RBF weights zero.
    pub fn new(setup: WorldSetup) -> Self {
        let nodes = setup
            .controller
            .estimator
            .as_ref()
            .map_or(0, RbfNetwork::states);
        assert!(
            nodes <= 3 * MAX_NODES,
            "RBF node count is validated by the scenario"
        );
        let dp = setup.plant.dim();
        let layout = Layout {
            filter: dp,
            plan: dp + 6,
            weights: dp + 12,
            dim: dp + 12 + nodes,
        };
        let n = setup.agents.len();
        let mut state = vec![0.0; n * layout.dim];
        for (a, x) in setup.agents.iter().zip(state.chunks_mut(layout.dim)) {
            setup.plant.init(&a.initial, &mut x[..dp]);
            put(x, layout.filter, &a.initial.attitude);
            match setup.controller.governor {
                // the governor starts the plan at the vehicle (control::governor)
                Some(_) => {
                    put(x, layout.plan, &a.initial.position);
                    put(x, layout.plan + 3, &a.initial.velocity);
                }
                None => put(x, layout.plan, &a.reference_at(0.0).p),
            }
        }
        Self {
            layout,
            nodes,
            step: 0,
            held: vec![Held::default(); n],
            drive: vec![0.0; n * nodes.max(1)],
            samples: vec![blank_sample(); n],
            scratch: Scratch::new(layout.dim),
            planned: vec![Vec3::zeros(); n],
            planned_v: vec![Vec3::zeros(); n],
            grid: NeighbourGrid::new(),
            external: Vec::new(),
            buffers: batched::Buffers::new(layout.dim, nodes),
            batched: match setup.kernel {
                Kernel::Scalar => Err("simulation.kernel = \"scalar\""),
                Kernel::Batched => Batched::new(&setup),
            },
            state,
            setup,
        }
    }

    /// The kernel that steps this world, and why it is not the batched one if it is not
    /// (`simulation.kernel = "scalar"`, or a configuration the batched kernel lacks).
    /// Steps with commands from outside ([`World::set_external`]) evaluate on the scalar
    /// kernel either way.
    pub fn kernel(&self) -> (Kernel, Option<&'static str>) {
        match &self.batched {
            Ok(_) => (Kernel::Batched, None),
            Err(why) => (Kernel::Scalar, Some(why)),
        }
    }

    /// The instruction set of the batched kernel (`None` on the scalar kernel).
    pub fn isa(&self) -> Option<Isa> {
        self.batched.as_ref().ok().map(Batched::isa)
    }

    /// Runs the batched kernel on `isa` from now on (tests, benchmarks): false when this
    /// CPU lacks it or the scalar kernel runs. Results are the same bits on every `isa`.
    pub fn set_isa(&mut self, isa: Isa) -> bool {
        self.batched.as_mut().is_ok_and(|b| b.set_isa(isa))
    }

    /// Steps every agent in lanes, in blocks of at most `w` lanes (8, 4, 2 or 1), from now
    /// on (tests, benchmarks): false for another `w` or when the scalar kernel runs.
    /// Results are the same bits at every width.
    pub fn set_block_width(&mut self, w: usize) -> bool {
        self.batched.as_mut().is_ok_and(|b| b.set_max_width(w))
    }

    /// The setup the world was built from.
    pub fn setup(&self) -> &WorldSetup {
        &self.setup
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.step as f64 * self.setup.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step
    }

    /// Number of agents.
    pub fn agents(&self) -> usize {
        self.setup.agents.len()
    }

    /// The samples of the last [`World::evaluate`].
    pub fn samples(&self) -> &[Sample] {
        &self.samples
    }

    /// The RBF weights of agent `i`.
    pub fn weights(&self, i: usize) -> &[f64] {
        let l = self.layout;
        &self.state[i * l.dim + l.weights..(i + 1) * l.dim]
    }

    /// Kinematics of agent `i` at the current time.
    pub fn kinematics(&self, i: usize) -> Kinematics {
        let l = self.layout;
        let x = &self.state[i * l.dim..(i + 1) * l.dim];
        self.setup.plant.kinematics(&x[..l.filter])
    }

    /// Position and velocity of ξ_d for agent `i` at the current time: the planned state
    /// with a planner, the reference without one.
    pub fn desired(&self, i: usize) -> (Vec3, Vec3) {
        let l = self.layout;
        match &self.setup.planner {
            Some(_) => {
                let x = &self.state[i * l.dim..(i + 1) * l.dim];
                (v3(x, l.plan), v3(x, l.plan + 3))
            }
            None => {
                let r = self.setup.agents[i].reference_at(self.time());
                (r.p, r.v)
            }
        }
    }

    /// Sets the external commands, one per agent, used by every [`World::evaluate`] from
    /// now on; an empty list returns control to the chain. Returns the expected count
    /// when the list has another length (nothing changes then).
    pub fn set_external(&mut self, commands: Vec<External>) -> Result<(), usize> {
        if !commands.is_empty() && commands.len() != self.agents() {
            return Err(self.agents());
        }
        self.external = commands;
        Ok(())
    }

    /// Evaluates the whole control chain at the current state, fills [`World::samples`]
    /// and holds the commands for the next [`World::advance`]. Returns the first divergence
    /// (lowest agent index) if any state or command is non-finite or beyond the limits.
    ///
    /// With `controller.filter.start = "command"` the first evaluation also places the
    /// command filter at the first command, x_f(0) = A_d(0) (spec §5), and evaluates again
    /// (A_d does not depend on x_f, so the second pass sees the same command).
    pub fn evaluate(&mut self) -> Result<(), Divergence> {
        if self.step == 0 && self.setup.controller.filter.start == FilterStart::Command {
            self.evaluate_all()?;
            let l = self.layout;
            for (x, h) in self.state.chunks_mut(l.dim).zip(&self.held) {
                put(x, l.filter, &h.attitude_cmd);
            }
        }
        self.evaluate_all()
    }

    fn evaluate_all(&mut self) -> Result<(), Divergence> {
        let t = self.time();
        let l = self.layout;
        let n = self.agents();
        if let Some(apf) = &self.setup.planner {
            for ((p, v), x) in self
                .planned
                .iter_mut()
                .zip(self.planned_v.iter_mut())
                .zip(self.state.chunks(l.dim))
            {
                *p = v3(x, l.plan);
                *v = v3(x, l.plan + 3);
            }
            self.grid.build(&self.planned, apf.params.range);
        }
        let setup = &self.setup;
        let nb = Neighbours {
            p: &self.planned,
            v: &self.planned_v,
            grid: &self.grid,
        };
        let nodes = self.nodes;
        let external = &self.external;
        let stride = nodes.max(1);
        let parallel = setup.parallel && n >= PARALLEL_MIN_AGENTS;
        if let (Ok(kernel), true) = (&self.batched, external.is_empty()) {
            let parallel = setup.parallel && n >= BATCHED_PARALLEL_MIN_AGENTS;
            let cx = batched::Ctx {
                kernel,
                setup,
                layout: l,
                nodes,
                t,
            };
            let work = |buf: &mut batched::Buffers,
                        (b, ((xs, held), (drive, samples))): BlockSlot<'_>| {
                let block = batched::EvalBlock {
                    first: b * L,
                    xs,
                    held,
                    drive,
                    samples,
                };
                batched::evaluate(&cx, buf, &nb, block)
            };
            let result = if parallel {
                self.state
                    .par_chunks(L * l.dim)
                    .zip(self.held.par_chunks_mut(L))
                    .zip(
                        self.drive
                            .par_chunks_mut(L * stride)
                            .zip(self.samples.par_chunks_mut(L)),
                    )
                    .enumerate()
                    .map_init(|| batched::Buffers::new(l.dim, nodes), work)
                    .flatten()
                    .min_by_key(|d| d.agent)
            } else {
                let buf = &mut self.buffers;
                self.state
                    .chunks(L * l.dim)
                    .zip(self.held.chunks_mut(L))
                    .zip(
                        self.drive
                            .chunks_mut(L * stride)
                            .zip(self.samples.chunks_mut(L)),
                    )
                    .enumerate()
                    .find_map(|slot| work(buf, slot))
            };
            return result.map_or(Ok(()), Err);
        }
        let work = |(i, ((x, held), (drive, sample))): AgentSlot<'_>| {
            evaluate_agent(
                setup,
                l,
                &nb,
                i,
                t,
                x,
                held,
                &mut drive[..nodes],
                sample,
                external.get(i),
            )
        };
        let result: Option<Divergence> = if parallel {
            self.state
                .par_chunks(l.dim)
                .zip(self.held.par_iter_mut())
                .zip(
                    self.drive
                        .par_chunks_mut(stride)
                        .zip(self.samples.par_iter_mut()),
                )
                .enumerate()
                .filter_map(work)
                .min_by_key(|d| d.agent)
        } else {
            self.state
                .chunks(l.dim)
                .zip(self.held.iter_mut())
                .zip(self.drive.chunks_mut(stride).zip(self.samples.iter_mut()))
                .enumerate()
                .find_map(work)
        };
        match result {
            Some(d) => Err(d),
            None => Ok(()),
        }
    }

    /// Advances every agent by one RK4 step with the commands held by the last
    /// [`World::evaluate`].
    pub fn advance(&mut self) {
        let t = self.time();
        let l = self.layout;
        let nodes = self.nodes;
        let stride = nodes.max(1);
        let setup = &self.setup;
        let n = self.agents();
        let drive = &self.drive;
        let held = &self.held;
        if let Ok(kernel) = &self.batched {
            let cx = batched::Ctx {
                kernel,
                setup,
                layout: l,
                nodes,
                t,
            };
            let work = |buf: &mut batched::Buffers, (b, xs): (usize, &mut [f64])| {
                let first = b * L;
                let nb = xs.len() / l.dim;
                let h = &held[first..first + nb];
                let d = &drive[first * stride..(first + nb) * stride];
                batched::advance(&cx, buf, first, xs, h, d);
            };
            if setup.parallel && n >= BATCHED_PARALLEL_MIN_AGENTS {
                self.state
                    .par_chunks_mut(L * l.dim)
                    .enumerate()
                    .for_each_init(|| batched::Buffers::new(l.dim, nodes), work);
            } else {
                let buf = &mut self.buffers;
                self.state
                    .chunks_mut(L * l.dim)
                    .enumerate()
                    .for_each(|slot| work(buf, slot));
            }
            self.step += 1;
            return;
        }
        let work = |scratch: &mut Scratch, (i, x): (usize, &mut [f64])| {
            let d = &drive[i * stride..i * stride + nodes];
            advance_agent(setup, l, i, t, x, &held[i], d, scratch);
        };
        if setup.parallel && n >= PARALLEL_MIN_AGENTS {
            self.state
                .par_chunks_mut(l.dim)
                .enumerate()
                .for_each_init(|| Scratch::new(l.dim), work);
        } else {
            let scratch = &mut self.scratch;
            self.state
                .chunks_mut(l.dim)
                .enumerate()
                .for_each(|a| work(scratch, a));
        }
        self.step += 1;
    }
}

/// A sample of zeros (the buffers before the first evaluation; tests).
pub(crate) fn blank_sample() -> Sample {
    let z = Vec3::zeros();
    let r = RefPoint { p: z, v: z, a: z };
    Sample {
        agent: 0,
        kin: Kinematics::at_rest(z),
        reference: r,
        desired: r,
        e: z,
        s: z,
        u: z,
        thrust: 0.0,
        attitude_cmd: z,
        attitude_ref: z,
        attitude_err: z,
        tau: z,
        disturbance: z,
        f_hat: z,
        weight_max: 0.0,
        guarded: false,
        infeasible: false,
        rotor_demand: 0.0,
        rotor_clamped: false,
        vf: VfMode::default(),
    }
}

pub(super) fn non_finite(v: &Vec3) -> Option<f64> {
    v.iter().copied().find(|x| !x.is_finite())
}

/// The first non-finite part of the kinematics, named as a divergence reports it.
pub(super) fn check_kinematics(kin: &Kinematics) -> Option<(&'static str, f64)> {
    [
        ("position", kin.position),
        ("velocity", kin.velocity),
        ("attitude", kin.attitude),
        ("attitude rate", kin.attitude_rate),
    ]
    .into_iter()
    .find_map(|(name, v)| non_finite(&v).map(|bad| (name, bad)))
}

/// The first non-finite part of the planned state ξ_d.
pub(super) fn check_desired(desired: &RefPoint) -> Option<(&'static str, f64)> {
    [
        ("planned position", desired.p),
        ("planned acceleration", desired.a),
    ]
    .into_iter()
    .find_map(|(name, v)| non_finite(&v).map(|bad| (name, bad)))
}

/// The first divergence bound the agent is beyond (tracking error, speed, tilt).
pub(super) fn check_limits(
    limits: &super::Limits,
    e: &Vec3,
    kin: &Kinematics,
) -> Option<(&'static str, f64)> {
    let err = e.norm();
    if err > limits.max_error {
        return Some(("tracking error norm(P - xi_d) (m)", err));
    }
    let speed = kin.velocity.norm();
    if speed > limits.max_speed {
        return Some(("speed norm(v) (m/s)", speed));
    }
    let tilt = kin.attitude.x.abs().max(kin.attitude.y.abs());
    if tilt > limits.max_tilt_deg.to_radians() {
        return Some(("tilt max(abs(roll), abs(pitch)) (deg)", tilt.to_degrees()));
    }
    None
}

/// The planner's part of one agent's evaluation (eq 15–22): ξ_d, the inter-agent push
/// and the virtual-force mode (ξ_d = ξ_r without a planner).
pub(super) fn plan_agent(
    setup: &WorldSetup,
    l: Layout,
    nb: &Neighbours<'_>,
    i: usize,
    x: &[f64],
    reference: &RefPoint,
    external: Option<&External>,
) -> (RefPoint, Vec3, VfMode) {
    let mut inter_push = Vec3::zeros();
    let mut mode = VfMode::default();
    let desired = match &setup.planner {
        None => *reference,
        Some(apf) => {
            let p = v3(x, l.plan);
            let v = v3(x, l.plan + 3);
            (inter_push, mode) = apf.interaction(i, &p, &v, reference, nb);
            let a = match external {
                Some(External::Gamma(g)) => *g,
                _ => apf.acceleration(&p, &v, reference, &inter_push, mode),
            };
            RefPoint { p, v, a }
        }
    };
    (desired, inter_push, mode)
}

#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_agent(
    setup: &WorldSetup,
    l: Layout,
    nb: &Neighbours<'_>,
    i: usize,
    t: f64,
    x: &[f64],
    held: &mut Held,
    drive: &mut [f64],
    out: &mut Sample,
    external: Option<&External>,
) -> Option<Divergence> {
    let diverged = |quantity: &str, value: f64| {
        Some(Divergence {
            t,
            agent: i,
            quantity: quantity.to_string(),
            value,
        })
    };
    let c = &setup.controller;
    let agent = &setup.agents[i];
    let kin = setup.plant.kinematics(&x[..l.filter]);
    if let Some((name, bad)) = check_kinematics(&kin) {
        return diverged(name, bad);
    }
    let (reference, yaw_d) = match external {
        Some(External::Setpoint { reference, yaw, .. }) => (*reference, *yaw),
        _ => (agent.reference_at(t), c.yaw_d),
    };
    let (desired, inter_push, mode) = plan_agent(setup, l, nb, i, x, &reference, external);
    // the reference governor without a planner (control::governor)
    let desired = match (&setup.planner, &c.governor) {
        (None, Some(g)) => g.shape(t, &agent.initial, &agent.reference_at(0.0), &desired),
        _ => desired,
    };
    if let Some((name, bad)) = check_desired(&desired) {
        return diverged(name, bad);
    }

    // position loop + estimator (eq 24–35)
    let surface = c.position.surface(&kin, &desired);
    let weights = &x[l.weights..l.dim];
    let mut f_hat = Vec3::zeros();
    if let Some(net) = &c.estimator {
        let mut h = [0.0; MAX_NODES];
        let n = net.nodes();
        let h = &mut h[..n];
        // one copy per estimated axis: z only in the paper (eq 13-14)
        for (j, &k) in net.axes().iter().enumerate() {
            net.hidden(&net.input_on(&surface, k), h);
            f_hat[k] = RbfNetwork::estimate(&weights[j * n..(j + 1) * n], h);
            net.drive(h, surface.s[k], &mut drive[j * n..(j + 1) * n]);
        }
    }
    let model = setup.plant.nominal();
    let u = c.position.control(&model, &surface, &kin, &desired, &f_hat);
    let u = match external {
        Some(External::AddU(d)) => u + d,
        Some(External::SetU(u)) | Some(External::Setpoint { u: Some(u), .. }) => *u,
        _ => u,
    };
    if let Some(bad) = non_finite(&u) {
        return diverged("thrust acceleration U", bad);
    }

    // thrust and desired attitude (eq 11–12), command filter, attitude loop (eq 46–53)
    let cmd = extract(&u, yaw_d, model.mass, &c.guard);
    if cmd.thrust == 0.0 {
        return diverged(
            "thrust command T (U = 0 leaves the attitude undefined)",
            0.0,
        );
    }
    let xf = v3(x, l.filter);
    let vf = v3(x, l.filter + 3);
    let target = AttitudeTarget {
        a: xf,
        a_dot: vf,
        a_ddot: c.filter.accel(&cmd.attitude, &xf, &vf),
    };
    let (thrust, tau, attitude_err) = match &c.attitude {
        // the SE(3) loop reads U itself (FLIGHT.md §2)
        AttitudeLaw::Se3(g) => match g.command(&kin, &u, yaw_d, model.mass) {
            Some(g) => (g.thrust, g.tau, g.e_r),
            None => return diverged("SE(3) desired attitude (F_des = 0 or along c1d)", 0.0),
        },
        AttitudeLaw::Skyform(g) => match g.command(&kin, &u, yaw_d, model.mass) {
            Some(g) => (g.thrust, g.tau, g.e_r),
            None => return diverged("SO(3) desired attitude (F_des = 0 or along c1d)", 0.0),
        },
        law => {
            let s = law.surface(&kin, &target);
            (cmd.thrust, law.control(&s, &target), s.e)
        }
    };
    let (thrust, tau) = match external {
        Some(External::Full { thrust, tau }) => (*thrust, *tau),
        _ => (thrust, tau),
    };
    if !thrust.is_finite() {
        return diverged("thrust command T", thrust);
    }
    if let Some(bad) = non_finite(&tau) {
        return diverged("attitude command tau", bad);
    }

    if let Some((name, bad)) = check_limits(&setup.limits, &surface.e, &kin) {
        return diverged(name, bad);
    }

    let act = match external {
        Some(External::Rotors(w)) => match setup.plant.hold_speeds(w) {
            Some(a) => a,
            None => return diverged("rotor speeds (the plant has none)", 0.0),
        },
        _ => setup
            .plant
            .hold(&x[..l.filter], &Actuation::new(thrust, tau)),
    };
    let (thrust, tau) = (act.thrust, act.tau);
    *held = Held {
        act,
        attitude_cmd: cmd.attitude,
        inter_push,
        mode,
        gamma: match external {
            Some(External::Gamma(g)) if setup.planner.is_some() => Some(*g),
            Some(External::Setpoint { .. }) if setup.planner.is_some() => Some(desired.a),
            _ => None,
        },
    };
    *out = Sample {
        agent: i,
        kin,
        reference,
        desired,
        e: surface.e,
        s: surface.s,
        u,
        thrust,
        attitude_cmd: cmd.attitude,
        attitude_ref: xf,
        attitude_err,
        tau,
        disturbance: agent.disturbance.eval(t, &kin),
        f_hat,
        weight_max: weights.iter().fold(0.0f64, |m, w| m.max(w.abs())),
        guarded: cmd.guarded,
        rotor_demand: held.act.rotor_demand,
        rotor_clamped: held.act.rotor_clamped,
        infeasible: cmd.infeasible,
        vf: mode,
    };
    None
}

#[allow(clippy::too_many_arguments)]
pub(super) fn advance_agent(
    setup: &WorldSetup,
    l: Layout,
    i: usize,
    t: f64,
    x: &mut [f64],
    held: &Held,
    drive: &[f64],
    scratch: &mut Scratch,
) {
    let c = &setup.controller;
    let agent = &setup.agents[i];
    let plant = &*setup.plant;
    setup
        .integrator
        .advance(x, t, setup.dt, scratch, |ts, x, dx| {
            let kin = plant.kinematics(&x[..l.filter]);
            let f = agent.disturbance.eval(ts, &kin);
            plant.derivative(&x[..l.filter], &held.act, &f, &mut dx[..l.filter]);
            let xf = v3(x, l.filter);
            let vf = v3(x, l.filter + 3);
            put(dx, l.filter, &vf);
            put(
                dx,
                l.filter + 3,
                &c.filter.accel(&held.attitude_cmd, &xf, &vf),
            );
            match &setup.planner {
                Some(apf) => {
                    let p = v3(x, l.plan);
                    let v = v3(x, l.plan + 3);
                    let a = held.gamma.unwrap_or_else(|| {
                        apf.acceleration(
                            &p,
                            &v,
                            &agent.reference_at(ts),
                            &held.inter_push,
                            held.mode,
                        )
                    });
                    put(dx, l.plan, &v);
                    put(dx, l.plan + 3, &a);
                }
                None => dx[l.plan..l.plan + 6].fill(0.0),
            }
            if let Some(net) = &c.estimator {
                net.weight_rate(drive, &x[l.weights..l.dim], &mut dx[l.weights..l.dim]);
            }
        });
}
