//! The world: every agent's state vector, the held commands of the current step, and
//! the two phases of a step — [`World::evaluate`] (the control chain, from the state at
//! the start of the step) and [`World::advance`] (one RK4 step under zero-order hold).

use super::agent::{advance_agent, evaluate_agent, put, v3, Held, Layout};
use super::batched::{self, Batched, Isa, L};
use super::contact::{Contact, Detector};
use super::{Divergence, External, Kernel, Sample, Scratch, WorldSetup};
use crate::communication::Network;
use crate::control::{FilterStart, PositionControl, MAX_LAW_STATES};
use crate::estimation::{AgentEstimator, Sensed};
use crate::estimator::rbf::MAX_NODES;
use crate::estimator::RbfNetwork;
use crate::math::Vec3;
use crate::planner::{NeighbourGrid, Neighbours};
use crate::plant::Kinematics;
use crate::reference::RefPoint;
use rayon::prelude::*;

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
    /// The link between the planners (`None`: ideal).
    network: Option<Network>,
    /// What each agent broadcasts this step, and where its vehicle is (for the range).
    broadcast: Vec<(Vec3, Vec3)>,
    flown: Vec<Vec3>,
    /// The contact detector (with `[collisions]`).
    contacts: Option<Detector>,
    /// Flown positions and velocities, for the detector.
    bodies: (Vec<Vec3>, Vec<Vec3>),
    /// Each agent's sensors and estimator (empty without sensing).
    estimators: Vec<AgentEstimator>,
    /// Their views of the last evaluation.
    sensed: Vec<Sensed>,
    /// The estimated kinematics the controllers read at the last evaluation.
    estimates: Vec<Kinematics>,
    /// The flown positions at the start of the step and the downwash acceleration they
    /// give each agent (with downwash).
    wake: (Vec<Vec3>, Vec<f64>),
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
        let (np, na) = (
            setup.controller.position.states(),
            setup.controller.attitude.states(),
        );
        assert!(
            np + na <= MAX_LAW_STATES,
            "the laws' state counts are fixed"
        );
        let layout = Layout {
            filter: dp,
            plan: dp + 6,
            weights: dp + 12,
            ctrl: dp + 12 + nodes,
            dim: dp + 12 + nodes + np + na,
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
            let (z_p, z_a) = x[layout.ctrl..].split_at_mut(np);
            setup.controller.position.initial_states(&a.initial, z_p);
            setup.controller.attitude.initial_states(&a.initial, z_a);
        }
        let estimators: Vec<AgentEstimator> = match &setup.sensing {
            Some(s) => setup
                .agents
                .iter()
                .enumerate()
                .map(|(i, a)| AgentEstimator::new(s, i, &a.initial))
                .collect(),
            None => Vec::new(),
        };
        Self {
            sensed: estimators.iter().map(|e| *e.sensed()).collect(),
            estimates: estimators.iter().map(AgentEstimator::estimate).collect(),
            estimators,
            layout,
            nodes,
            step: 0,
            held: vec![Held::default(); n],
            drive: vec![0.0; n * nodes.max(1)],
            samples: vec![Sample::blank(); n],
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
            network: match (&setup.communication, &setup.planner) {
                (Some((link, seed)), Some(apf)) => Some(Network::new(
                    link,
                    n,
                    setup.dt,
                    apf.params.range,
                    *seed,
                    setup.parallel,
                )),
                _ => None,
            },
            broadcast: Vec::new(),
            flown: Vec::new(),
            contacts: setup.collisions.clone().map(|c| Detector::new(c, n)),
            bodies: (Vec::new(), Vec::new()),
            wake: (Vec::new(), Vec::new()),
            state,
            setup,
        }
    }

    /// The link layer (`None`: the ideal link).
    pub fn network(&self) -> Option<&Network> {
        self.network.as_ref()
    }

    /// The state agent `i` broadcasts to the others' planners (docs/model.md §13): its
    /// planned position and velocity (ξ_i^d, ξ̇_i^d), the state the inter-agent terms
    /// read (§3.4), or with `communication.broadcast = "estimate"` the position and
    /// velocity it believes its vehicle has ([`World::estimate`]). A crashed agent's
    /// planned position is NaN either way: it sends nothing.
    fn broadcast_state(&self, i: usize) -> (Vec3, Vec3) {
        let estimate = self
            .setup
            .communication
            .as_ref()
            .is_some_and(|(c, _)| c.broadcast == crate::communication::Broadcast::Estimate);
        if estimate && self.planned[i].x.is_finite() {
            let k = self.estimate(i);
            (k.position, k.velocity)
        } else {
            (self.planned[i], self.planned_v[i])
        }
    }

    /// Runs the link layer's step: broadcasts, deliveries, ages.
    fn communicate(&mut self) {
        let Some(net) = &self.network else {
            return;
        };
        let n = self.agents();
        if net.sends_at(self.step) {
            let l = self.layout;
            let plant = &self.setup.plant;
            self.flown = self
                .state
                .chunks(l.dim)
                .map(|x| plant.kinematics(&x[..l.filter]).position)
                .collect();
        }
        let states: Vec<(Vec3, Vec3)> = (0..n).map(|i| self.broadcast_state(i)).collect();
        self.broadcast = states;
        if let Some(net) = &mut self.network {
            net.step(self.step, &self.broadcast, &self.flown);
        }
    }

    /// The contacts that began at the last [`World::evaluate`] (empty without collisions).
    pub fn contacts(&self) -> &[Contact] {
        self.contacts.as_ref().map_or(&[], Detector::fresh)
    }

    /// Which agents have crashed (empty without collisions): a crashed agent is out of
    /// the world — not evaluated, not advanced, not seen by the others' planners — and
    /// its sample stays the last one it flew.
    pub fn crashed(&self) -> &[bool] {
        self.contacts.as_ref().map_or(&[], Detector::crashed)
    }

    /// Finds the contacts of the samples just evaluated; a crash moves the world onto the
    /// scalar kernel, which steps agents one by one and so can leave the crashed ones out.
    fn detect(&mut self) {
        let Some(d) = self.contacts.as_mut() else {
            return;
        };
        let (p, v) = &mut self.bodies;
        p.clear();
        v.clear();
        p.extend(self.samples.iter().map(|s| s.kin.position));
        v.extend(self.samples.iter().map(|s| s.kin.velocity));
        let t = self.step as f64 * self.setup.dt;
        if d.detect(t, self.setup.dt, p, v) && self.batched.is_ok() {
            self.batched = Err("an agent crashed (the batched kernel steps every agent)");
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

    /// The sensing view of every agent at the last [`World::evaluate`] (empty without
    /// sensors or estimation).
    pub fn sensed(&self) -> &[Sensed] {
        &self.sensed
    }

    /// The state agent `i` believes it is in, which its controllers read: the estimate
    /// under `[estimation]` (as of the last [`World::evaluate`]), the truth otherwise.
    pub fn estimate(&self, i: usize) -> Kinematics {
        match self.estimators.get(i) {
            Some(e)
                if self.setup.sensing.is_some_and(|s| {
                    s.estimation.kind != crate::estimation::EstimationKind::Truth
                }) =>
            {
                e.estimate()
            }
            _ => self.kinematics(i),
        }
    }

    /// The RBF weights of agent `i`.
    pub fn weights(&self, i: usize) -> &[f64] {
        let l = self.layout;
        &self.state[i * l.dim + l.weights..i * l.dim + l.ctrl]
    }

    /// The states of agent `i`'s laws (integrators, filters; `control::LawState`): the
    /// position law's, then the attitude law's; empty for memoryless laws.
    pub fn law_states(&self, i: usize) -> &[f64] {
        let l = self.layout;
        &self.state[i * l.dim + l.ctrl..(i + 1) * l.dim]
    }

    /// Kinematics of agent `i` at the current time.
    pub fn kinematics(&self, i: usize) -> Kinematics {
        let l = self.layout;
        let x = &self.state[i * l.dim..(i + 1) * l.dim];
        self.setup.plant.kinematics(&x[..l.filter])
    }

    /// ξ_r of agent `i` at the current time, on what its last evaluation built it on
    /// (the shared reference, or the leader's state it received: docs/model.md §13.1).
    pub fn reference(&self, i: usize) -> RefPoint {
        self.setup.agents[i].reference_on(&self.held[i].anchor, self.time())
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
    /// command filter at the first command, x_f(0) = A_d(0) (docs/model.md §5.3), and evaluates again
    /// (A_d does not depend on x_f, so the second pass sees the same command).
    pub fn evaluate(&mut self) -> Result<(), Divergence> {
        if self.step == 0 && self.setup.controller.filter.start == FilterStart::Command {
            self.evaluate_all()?;
            let l = self.layout;
            for (x, h) in self.state.chunks_mut(l.dim).zip(&self.held) {
                put(x, l.filter, &h.attitude_cmd);
            }
        }
        self.evaluate_all()?;
        self.downwash();
        self.detect();
        Ok(())
    }

    /// The downwash over the coming step (docs/model.md §17.2): from the flown positions
    /// at its start, held over the step as part of each agent's F (and its sample's).
    fn downwash(&mut self) {
        let Some(d) = &self.setup.downwash else {
            return;
        };
        let crashed = self.contacts.as_ref().map_or(&[][..], Detector::crashed);
        let (p, a) = &mut self.wake;
        p.clear();
        p.extend(self.samples.iter().map(|s| s.kin.position));
        d.field(p, crashed, self.setup.parallel, a);
        for ((h, s), a) in self.held.iter_mut().zip(&mut self.samples).zip(a.iter()) {
            h.wake = Some(*a);
            s.disturbance.z += a;
        }
    }

    /// Samples every agent's sensors and advances its estimator to the current step
    /// (what [`World::evaluate`] does first). Once per step: a second call for the same
    /// step changes nothing, so calling it before [`World::evaluate`] changes no result.
    pub fn sense(&mut self) {
        if self.estimators.is_empty() {
            return;
        }
        let (t, step, l) = (self.time(), self.step, self.layout);
        let plant = &*self.setup.plant;
        let update = |((e, x), (s, k)): (
            (&mut AgentEstimator, &[f64]),
            (&mut Sensed, &mut Kinematics),
        )| {
            let truth = plant.kinematics(&x[..l.filter]);
            *s = *e.update(step, t, &truth);
            *k = s.estimate;
        };
        if self.setup.parallel && self.agents() >= PARALLEL_MIN_AGENTS {
            self.estimators
                .par_iter_mut()
                .zip(self.state.par_chunks(l.dim))
                .zip(
                    self.sensed
                        .par_iter_mut()
                        .zip(self.estimates.par_iter_mut()),
                )
                .for_each(update);
        } else {
            self.estimators
                .iter_mut()
                .zip(self.state.chunks(l.dim))
                .zip(self.sensed.iter_mut().zip(self.estimates.iter_mut()))
                .for_each(update);
        }
    }

    fn evaluate_all(&mut self) -> Result<(), Divergence> {
        self.sense();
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
            if let Some(d) = &self.contacts {
                for (p, _) in self.planned.iter_mut().zip(d.crashed()).filter(|(_, &c)| c) {
                    *p = Vec3::repeat(f64::NAN);
                }
            }
            match self.network {
                None => self.grid.build(&self.planned, apf.params.range),
                Some(_) => self.communicate(),
            }
        }
        let setup = &self.setup;
        let nb = Neighbours {
            p: &self.planned,
            v: &self.planned_v,
            grid: &self.grid,
            received: self.network.as_ref(),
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
        let crashed = self.contacts.as_ref().map_or(&[][..], Detector::crashed);
        let estimates = match setup.sensing {
            Some(s) if s.estimation.kind != crate::estimation::EstimationKind::Truth => {
                &self.estimates[..]
            }
            _ => &[],
        };
        let work = |(i, ((x, held), (drive, sample))): AgentSlot<'_>| {
            if crashed.get(i).copied().unwrap_or(false) {
                return None;
            }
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
                estimates.get(i),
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
        let crashed = self.contacts.as_ref().map_or(&[][..], Detector::crashed);
        let work = |scratch: &mut Scratch, (i, x): (usize, &mut [f64])| {
            if crashed.get(i).copied().unwrap_or(false) {
                return;
            }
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
