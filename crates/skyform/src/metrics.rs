//! Numbers that summarise a run: settling times, errors, effort and chattering, the
//! disturbance estimate, and formation safety. [`MetricsObserver`] accumulates them
//! step by step (every dt, not only at output times) and [`RunSummary`] is what
//! `summary.json` contains.

pub mod encounter;
pub mod estimate;
mod formation;
pub mod outcome;
pub mod pairs;
mod tracking;

pub use encounter::{Encounter, ENCOUNTER_GAP};
pub use outcome::{Miss, RunOutcome};

use crate::math::Vec3;
use crate::planner::{Obstacle, SphereIndex};
use crate::sim::contact::{Contact, OnContact};
use crate::sim::{Divergence, Observer, Outcome, Sample, SimError, StepView};
use formation::{formation_step, AgentAcc, Formation};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
pub(crate) use tracking::ErrorAcc;
use tracking::{StepCtx, TrackingLanes};

/// Metric settings (scenario table `[metrics]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Position settling tolerance (m). Default 0.01.
    pub position_tol: f64,
    /// Attitude settling tolerance (rad). Default 0.01.
    pub attitude_tol: f64,
    /// Window [start, end] (s) for the steady-state max |e_z|. Default [10, 20].
    pub steady_window: [f64; 2],
    /// An agent is stuck when its progress along the reference stalls this long (s). Default 10.
    pub stuck_time: f64,
    /// Progress stalls while the planned velocity along the reference direction is below
    /// this fraction of the reference speed… Default 0.1.
    pub stall_fraction: f64,
    /// …and the plan lags the reference by more than this along the reference's direction
    /// of travel (m). Default 1.
    pub stall_lag: f64,
    /// Inter-agent distances are tracked below this range (m). Default 5 (the paper's R_ς).
    pub pair_range: f64,
    /// \[skyform\] A plan farther than this from its reference (m), in any direction, while
    /// neither stalled nor near an obstacle, is away; default 10.
    pub capture_distance: f64,
    /// \[skyform\] …and captured when one such stretch lasts longer than this (s); default 20.
    pub capture_time: f64,
    /// \[skyform\] Propeller radius (m) of the airframe, for the safety distance; default
    /// 0.127 (a 10-inch propeller, the class of the paper's 1.1 kg, 0.21 m-arm vehicle).
    pub propeller_radius: f64,
    /// \[skyform\] Closest allowed flown distance between two agents' centres (m): two
    /// airframes touch below it. Default 2 (vehicle.arm + propeller_radius), filled in
    /// when the scenario is read.
    pub safety_distance: Option<f64>,
    /// \[skyform\] A run that ran to its end is `lost` when an agent is farther than this
    /// from its plan after the position bound (m; [`outcome`]). Default 1.
    pub lost_distance: f64,
}

impl MetricsConfig {
    /// The safety distance: the given one, else 2 (arm + propeller radius).
    pub fn safety_distance_for(&self, arm: f64) -> f64 {
        self.safety_distance
            .unwrap_or(2.0 * (arm + self.propeller_radius))
    }
}

impl Default for MetricsConfig {
    fn default() -> Self {
        Self {
            position_tol: 0.01,
            attitude_tol: 0.01,
            steady_window: [10.0, 20.0],
            stuck_time: 10.0,
            stall_fraction: 0.1,
            stall_lag: 1.0,
            pair_range: 5.0,
            capture_distance: 10.0,
            capture_time: 20.0,
            propeller_radius: 0.127,
            safety_distance: None,
            lost_distance: 1.0,
        }
    }
}

/// Statistics of one error signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Last time |e| exceeded the tolerance (s); 0 if never; `null` if it still did at the end.
    pub settling_time: Option<f64>,
    /// max |e| over the run.
    pub max_abs: f64,
    /// max |e| after the convergence bound (0 if the run ended before it).
    pub max_abs_after_bound: f64,
    /// RMS of e over the run.
    pub rms: f64,
}

/// One stretch of time during which a virtual force was active.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Activation {
    /// Agent index.
    pub agent: usize,
    /// "inter-agent" or "obstacle".
    pub kind: &'static str,
    /// Start (s).
    pub start: f64,
    /// End (s); the end of the run if still active.
    pub end: f64,
}

/// Formation and safety numbers of one agent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FormationMetrics {
    /// Minimum distance of the flown position to each obstacle centre (m). With more than
    /// 64 obstacles only approaches within `metrics.pair_range` of a sphere are tracked
    /// (`null` otherwise).
    pub min_obstacle_center_distance: Vec<f64>,
    /// Minimum distance of the flown position to each obstacle sphere (m, negative inside).
    pub min_obstacle_surface_distance: Vec<f64>,
    /// Minimum distance of the planned position to each obstacle sphere (m).
    pub min_planned_surface_distance: Vec<f64>,
    /// Minimum flown distance to any other agent within `pair_range` (m); `null` if none came that close.
    pub min_agent_distance: Option<f64>,
    /// max ‖ξ̈_d‖ = ‖Γ‖ over the run (m/s²).
    pub max_planned_acceleration: f64,
    /// ‖ξ_d − ξ_r‖ at the end (m).
    pub final_plan_offset: f64,
    /// max ‖ξ_d − ξ_r‖ over the run (m).
    pub max_plan_offset: f64,
    /// Longest stall of progress along the reference (s).
    pub longest_stall: f64,
    /// The longest stall exceeded `stuck_time`.
    pub stuck: bool,
    /// Number of steps with a virtual force active.
    pub vf_steps: u64,
    /// \[skyform\] Longest stretch (s) the plan was farther than `metrics.capture_distance`
    /// from its reference while neither stalled nor near an obstacle.
    pub capture_duration: f64,
    /// \[skyform\] `capture_duration` exceeded `metrics.capture_time`.
    pub captured: bool,
    /// \[skyform\] `min_agent_distance` is below the safety distance.
    pub separation_violation: bool,
    /// \[skyform\] Along-track lag of the plan behind its reference at the end, over the
    /// reference speed (s; 0 for a reference at rest).
    pub final_delay: f64,
    /// \[skyform\] Length of the flown path (m).
    pub path_length: f64,
    /// \[skyform\] Length of the reference path over the same time (m).
    pub reference_length: f64,
}

/// All metrics of one agent.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AgentMetrics {
    /// Agent index.
    pub agent: usize,
    /// Position error P − ξ_d per axis.
    pub position: [ErrorStats; 3],
    /// Attitude error against the filtered reference the controller tracks, per axis.
    pub attitude: [ErrorStats; 3],
    /// Attitude error against the raw A_d of eq 12, per axis.
    pub attitude_raw: [ErrorStats; 3],
    /// max(|roll|, |pitch|) after the position bound (rad): the amplitude of any
    /// limit cycle the loops settle into.
    pub max_tilt_after_bound: f64,
    /// Peak thrust (N).
    pub peak_thrust: f64,
    /// Peak thrust after t = 1 s (N).
    pub peak_thrust_after_1s: f64,
    /// Peak |τ| per axis (rad/s²).
    pub peak_tau: [f64; 3],
    /// Peak |τ| over the axes after the attitude bound (rad/s²).
    pub peak_tau_after_bound: f64,
    /// Σ|τ_k − τ_{k−1}| / duration per axis (rad/s³): a chattering measure.
    pub tau_variation_per_s: [f64; 3],
    /// max |e_z| inside the steady window (m); `null` if the run did not reach it.
    pub steady_max_abs_ez: Option<f64>,
    /// RMS of f̂_z − f_z (m/s²).
    pub fz_estimate_rms_error: f64,
    /// max |Ŵ_j| over the run.
    pub max_abs_weight: f64,
    /// Steps in which the command guard changed the command.
    pub guarded_steps: u64,
    /// Steps in which the command as written was infeasible (u_z ≤ 0).
    pub infeasible_steps: u64,
    /// Largest |rotor thrust| the plant's allocation asked for, before the limits (N; 0 for
    /// the paper model, which has no rotors).
    pub peak_rotor_demand: f64,
    /// Steps on which a rotor command was clamped to its limits.
    pub rotor_clamped_steps: u64,
    /// \[skyform\] max ‖P − ξ_d‖ after the position bound (the last ‖P − ξ_d‖ if the run
    /// ended before it; m): how far the agent misses its plan.
    pub miss_distance: f64,
    /// \[skyform\] `miss_distance` exceeds `metrics.lost_distance`.
    pub lost: bool,
    /// Formation numbers (only with a planner).
    pub formation: Option<FormationMetrics>,
    /// \[skyform\] How far the state estimate the controllers read was from the truth
    /// (absent with `[estimation]` kind = "truth" or without it).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub estimation: Option<estimate::EstimateMetrics>,
    /// \[skyform\] The contact that crashed this agent (absent while it flies).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crash: Option<Contact>,
}

/// \[skyform\] The collisions of a run (`[collisions]`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CollisionSummary {
    /// What a contact did: `"crash"` or `"record"`.
    pub on_contact: OnContact,
    /// Body radius r_b (m).
    pub body_radius: f64,
    /// Agents crashed.
    pub crashed: usize,
    /// Every contact, in time order.
    pub contacts: Vec<Contact>,
}

/// Convergence bounds of the configured laws.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Bounds {
    /// Position bound (s): T_c1 + T_c2 for PTSMC.
    pub position: f64,
    /// Attitude bound (s): T_c3 + T_c4 for PTSMC.
    pub attitude: f64,
}

/// Everything `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunSummary {
    /// The outcome class: "completed", "lost", "crashed" or "diverged" ([`RunOutcome`]).
    pub status: &'static str,
    /// What diverged, when, where.
    pub divergence: Option<Divergence>,
    /// Time of the last observed sample (s).
    pub t_end: f64,
    /// Steps observed.
    pub steps: u64,
    /// Step dt (s).
    pub dt: f64,
    /// Convergence bounds of the laws.
    pub bounds: Bounds,
    /// Per-agent metrics, in agent order.
    pub agents: Vec<AgentMetrics>,
    /// Every virtual-force activation.
    pub vf_activations: Vec<Activation>,
    /// \[skyform\] The safety distance the separations are judged against (m; `null`
    /// without a planner).
    pub safety_distance: Option<f64>,
    /// \[skyform\] Every inter-agent encounter (`null`-free, empty without a planner).
    pub encounters: Vec<Encounter>,
    /// \[skyform\] Message counts and ages with `[communication]` (absent with the ideal link).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub communication: Option<crate::communication::CommunicationMetrics>,
    /// \[skyform\] Contacts and crashes (absent without `[collisions]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collisions: Option<CollisionSummary>,
}

impl AgentMetrics {
    /// The worst axis of max |P − ξ_d| after the position bound T_c1 + T_c2 (m).
    pub fn max_position_error_after_bound(&self) -> f64 {
        self.position
            .iter()
            .map(|p| p.max_abs_after_bound)
            .fold(0.0, f64::max)
    }
}

impl RunSummary {
    /// Agents whose longest stall exceeded `metrics.stuck_time` (deadlocked).
    pub fn deadlocked(&self) -> usize {
        self.count(|f| f.stuck)
    }
    /// Agents captured (see [`FormationMetrics::captured`]).
    pub fn captured(&self) -> usize {
        self.count(|f| f.captured)
    }
    /// Agents crashed (0 without collisions).
    pub fn crashes(&self) -> usize {
        self.collisions.as_ref().map_or(0, |c| c.crashed)
    }
    /// Agents closer to another than the safety distance.
    pub fn separation_violations(&self) -> usize {
        self.count(|f| f.separation_violation)
    }
    /// Why the run fails as an avoidance result (a deadlock or a capture), if it does;
    /// `None` without a planner or when neither happened.
    pub fn avoidance_failure(&self) -> Option<String> {
        let (d, c) = (self.deadlocked(), self.captured());
        match (d, c) {
            (0, 0) => None,
            (d, 0) => Some(format!("deadlock ({d} agents stuck)")),
            (0, c) => Some(format!("capture ({c} agents captured)")),
            (d, c) => Some(format!(
                "deadlock ({d} agents stuck) and capture ({c} agents captured)"
            )),
        }
    }
    fn count(&self, f: impl Fn(&FormationMetrics) -> bool) -> usize {
        self.agents
            .iter()
            .filter(|a| a.formation.as_ref().is_some_and(&f))
            .count()
    }
    /// The worst settling time over the agents' position axes (`None` if any is unsettled).
    pub fn position_settling(&self) -> Option<f64> {
        worst(self.agents.iter().flat_map(|a| a.position.iter()))
    }
    /// The worst settling time over the agents' attitude axes (filtered reference).
    pub fn attitude_settling(&self) -> Option<f64> {
        worst(self.agents.iter().flat_map(|a| a.attitude.iter()))
    }
}

fn worst<'a>(it: impl Iterator<Item = &'a ErrorStats>) -> Option<f64> {
    it.map(|s| s.settling_time)
        .try_fold(0.0f64, |m, s| s.map(|s| m.max(s)))
}

/// Above this many obstacles the per-obstacle minima are tracked only while an agent is
/// within `pair_range` of the sphere (the others stay `null`), so metrics cost does not
/// grow with the size of the obstacle field.
pub const INDEX_OBSTACLES: usize = 64;

/// Accumulates [`AgentMetrics`] over a run.
pub struct MetricsObserver {
    cfg: MetricsConfig,
    bounds: Bounds,
    obstacles: Option<Vec<Obstacle>>,
    obstacle_index: Option<SphereIndex>,
    agents: Vec<AgentAcc>,
    /// tracking errors, effort and the estimator, eight agents to a block of lanes
    tracking: TrackingLanes,
    activations: Vec<Activation>,
    t_first: f64,
    t_last: f64,
    dt: f64,
    steps: u64,
    pairs: pairs::ClosePairs,
    positions: Vec<Vec3>,
    summary: Option<RunSummary>,
    safety: f64,
    encounters: encounter::EncounterTracker,
    tracks: Vec<encounter::Track>,
    link: Option<crate::communication::CommunicationMetrics>,
    misses: Vec<Miss>,
    /// the collision model (on_contact, r_b), every contact so far, each agent's crash
    collisions: Option<(OnContact, f64)>,
    contacts: Vec<Contact>,
    crash: Vec<Option<Contact>>,
    /// estimate errors, one per agent (empty unless a filter feeds the controllers)
    estimates: Vec<estimate::EstimateAcc>,
}

impl MetricsObserver {
    /// A metrics observer. `obstacles` is `Some` when the world has a planner.
    pub fn new(cfg: MetricsConfig, bounds: Bounds, obstacles: Option<Vec<Obstacle>>) -> Self {
        let obstacle_index = obstacles
            .as_ref()
            .filter(|o| o.len() > INDEX_OBSTACLES)
            .and_then(|o| SphereIndex::of_obstacles(o, cfg.pair_range));
        Self {
            cfg,
            bounds,
            obstacles,
            obstacle_index,
            agents: Vec::new(),
            tracking: TrackingLanes::default(),
            activations: Vec::new(),
            t_first: 0.0,
            t_last: 0.0,
            dt: 0.0,
            steps: 0,
            pairs: pairs::ClosePairs::new(cfg.pair_range),
            positions: Vec::new(),
            summary: None,
            safety: cfg.safety_distance_for(crate::plant::VehicleParams::default().arm),
            encounters: Default::default(),
            tracks: Vec::new(),
            link: None,
            misses: Vec::new(),
            collisions: None,
            contacts: Vec::new(),
            crash: Vec::new(),
            estimates: Vec::new(),
        }
    }

    /// Reports the contacts of a world with collisions (`on_contact`, body radius r_b).
    pub fn with_collisions(mut self, collisions: Option<(OnContact, f64)>) -> Self {
        self.collisions = collisions;
        self
    }

    /// The summary, available after the run finished.
    pub fn summary(&self) -> Option<&RunSummary> {
        self.summary.as_ref()
    }

    /// Takes the summary out.
    pub fn into_summary(self) -> Option<RunSummary> {
        self.summary
    }

    fn agent_metrics(&self, i: usize, a: &AgentAcc) -> AgentMetrics {
        let duration = (self.t_last - self.t_first).max(self.dt);
        let tr = self.tracking.stats(i);
        AgentMetrics {
            agent: i,
            position: tr.position,
            attitude: tr.attitude,
            attitude_raw: tr.attitude_raw,
            max_tilt_after_bound: tr.max_tilt_after,
            peak_thrust: tr.peak_thrust,
            peak_thrust_after_1s: tr.peak_thrust_1s,
            peak_tau: tr.peak_tau,
            peak_tau_after_bound: tr.peak_tau_after,
            tau_variation_per_s: tr.tau_tv.map(|v| v / duration),
            steady_max_abs_ez: tr.steady,
            fz_estimate_rms_error: tr.fz_rms,
            max_abs_weight: tr.max_w,
            guarded_steps: tr.guarded,
            infeasible_steps: tr.infeasible,
            peak_rotor_demand: tr.rotor_demand,
            rotor_clamped_steps: tr.rotor_clamped,
            miss_distance: self.misses[i].distance(),
            lost: self.misses[i].distance() > self.cfg.lost_distance,
            formation: self.obstacles.as_ref().map(|_| FormationMetrics {
                min_obstacle_center_distance: a.min_obstacle.iter().map(|m| m[0]).collect(),
                min_obstacle_surface_distance: a.min_obstacle.iter().map(|m| m[1]).collect(),
                min_planned_surface_distance: a.min_obstacle.iter().map(|m| m[2]).collect(),
                min_agent_distance: a.min_agent,
                max_planned_acceleration: a.max_gamma,
                final_plan_offset: a.final_offset,
                max_plan_offset: a.max_offset,
                longest_stall: a.longest_stall,
                stuck: a.longest_stall > self.cfg.stuck_time,
                vf_steps: a.vf_steps,
                capture_duration: a.capture.longest(),
                captured: a.capture.longest() > self.cfg.capture_time,
                separation_violation: a.min_agent.is_some_and(|d| d < self.safety),
                final_delay: if a.track.speed > 0.0 {
                    a.track.lag / a.track.speed
                } else {
                    0.0
                },
                path_length: a.path,
                reference_length: a.ref_path,
            }),
            estimation: self.estimates.get(i).map(estimate::EstimateAcc::metrics),
            crash: self.crash.get(i).copied().flatten(),
        }
    }
}

impl Observer for MetricsObserver {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let t = step.t;
        if self.agents.is_empty() {
            let k = self.obstacles.as_ref().map_or(0, Vec::len);
            self.agents = vec![
                AgentAcc {
                    min_obstacle: vec![[f64::INFINITY; 3]; k],
                    ..AgentAcc::default()
                };
                step.samples.len()
            ];
            self.misses = vec![Miss::default(); step.samples.len()];
            self.crash = vec![None; step.samples.len()];
            if step.sensed.first().is_some_and(|s| s.filtered) {
                self.estimates = vec![Default::default(); step.sensed.len()];
            }
            self.t_first = t;
        }
        for (i, (acc, s)) in self.estimates.iter_mut().zip(step.sensed).enumerate() {
            if !step.crashed.get(i).copied().unwrap_or(false) {
                acc.add(s);
            }
        }
        for (m, s) in self.misses.iter_mut().zip(step.samples) {
            m.add(t, s.e, self.bounds.position);
        }
        for c in step.contacts {
            self.contacts.push(*c);
            if self.collisions.is_some_and(|(o, _)| o == OnContact::Crash) {
                self.crash[c.agent].get_or_insert(*c);
                if let crate::sim::contact::Other::Agent(j) = c.with {
                    self.crash[j].get_or_insert(*c);
                }
            }
        }
        let crashed = |i: usize| step.crashed.get(i).copied().unwrap_or(false);
        self.t_last = t;
        self.dt = step.dt;
        self.steps += 1;
        let ctx = StepCtx {
            t,
            dt: step.dt,
            cfg: self.cfg,
            bounds: self.bounds,
        };
        let formation = match &self.obstacles {
            Some(obstacles) => {
                self.positions.clear();
                // a crashed agent has left the world: no distances to it
                self.positions
                    .extend(step.samples.iter().enumerate().map(|(i, s)| {
                        if crashed(i) {
                            Vec3::repeat(f64::NAN)
                        } else {
                            s.kin.position
                        }
                    }));
                Some(Formation {
                    obstacles,
                    index: self.obstacle_index.as_ref(),
                    positions: &self.positions,
                })
            }
            None => None,
        };
        self.tracking.step(step.samples, &ctx);
        if let Some(f) = &formation {
            // every agent's accumulator is touched by that agent only: the parallel loop
            // gives the same numbers as the serial one
            let work = |(i, (acc, s)): (usize, (&mut AgentAcc, &Sample))| {
                if !crashed(i) {
                    formation_step(acc, i, s, f, &ctx);
                }
            };
            if step.samples.len() >= PARALLEL_MIN_AGENTS {
                self.agents
                    .par_iter_mut()
                    .zip(step.samples.par_iter())
                    .enumerate()
                    .for_each(work);
            } else {
                self.agents
                    .iter_mut()
                    .zip(step.samples.iter())
                    .enumerate()
                    .for_each(work);
            }
        }
        if self.obstacles.is_some() {
            self.tracks.clear();
            self.tracks.extend(self.agents.iter().map(|a| a.track));
            // each pair within pair_range once (min and the encounters do not depend on
            // the order the pairs come in)
            for &(i, j, d) in self.pairs.update(&self.positions) {
                for k in [i, j] {
                    let m = &mut self.agents[k as usize].min_agent;
                    *m = Some(m.map_or(d, |m| m.min(d)));
                }
                self.encounters
                    .see(t, i as usize, j as usize, d, &self.tracks);
                if let Some(net) = step.link {
                    let (i, j) = (i as usize, j as usize);
                    let ages = [net.age(i, j), net.age(j, i)];
                    self.encounters.see_messages(i, j, ages, net.stale_after());
                }
            }
            self.encounters.close_stale(t, &self.tracks, self.safety);
        }
        self.link = step.link.map(crate::communication::Network::metrics);
        Ok(())
    }

    fn finish(&mut self, outcome: &Outcome) -> Result<(), SimError> {
        let t_end = self.t_last;
        for (i, acc) in self.agents.iter_mut().enumerate() {
            for (slot, kind) in [(0, "inter-agent"), (1, "obstacle")] {
                if let Some(start) = acc.vf_open[slot].take() {
                    acc.activations.push(Activation {
                        agent: i,
                        kind,
                        start,
                        end: t_end,
                    });
                }
            }
            // per agent in time order; agents in index order
            acc.activations.sort_by(|a, b| a.start.total_cmp(&b.start));
            self.activations.append(&mut acc.activations);
        }
        let agents = self
            .agents
            .iter()
            .enumerate()
            .map(|(i, a)| self.agent_metrics(i, a))
            .collect();
        let divergence = match outcome {
            Outcome::Completed { .. } => None,
            Outcome::Diverged(d) => Some(d.clone()),
        };
        let miss = self.misses.iter().map(Miss::distance).fold(0.0, f64::max);
        let crashed = self.crash.iter().filter(|c| c.is_some()).count();
        let status =
            RunOutcome::classify(divergence.is_some(), crashed, miss, self.cfg.lost_distance)
                .as_str();
        self.summary = Some(RunSummary {
            status,
            divergence,
            t_end,
            steps: self.steps,
            dt: self.dt,
            bounds: self.bounds,
            agents,
            vf_activations: std::mem::take(&mut self.activations),
            safety_distance: self.obstacles.as_ref().map(|_| self.safety),
            encounters: std::mem::take(&mut self.encounters).finish(&self.tracks, self.safety),
            communication: self.link,
            collisions: self.collisions.map(|(on_contact, body_radius)| {
                let mut contacts = std::mem::take(&mut self.contacts);
                contacts.sort_by(|a, b| {
                    a.t.total_cmp(&b.t)
                        .then((a.agent, a.with).cmp(&(b.agent, b.with)))
                });
                CollisionSummary {
                    on_contact,
                    body_radius,
                    crashed,
                    contacts,
                }
            }),
        });
        Ok(())
    }
}

/// Agents below this count are accumulated on one thread.
const PARALLEL_MIN_AGENTS: usize = 64;

/// Virtual-force activations with every on/off flicker shorter than `gap` (s) merged:
/// two activations of one agent and kind, the second starting at most `gap` after the
/// first ended, become one. Sorted by start, agent, kind (deterministic).
pub fn merge_activations(list: &[Activation], gap: f64) -> Vec<Activation> {
    let mut sorted = list.to_vec();
    sorted.sort_by(|a, b| {
        (a.agent, a.kind)
            .cmp(&(b.agent, b.kind))
            .then(a.start.total_cmp(&b.start))
    });
    let mut out: Vec<Activation> = Vec::with_capacity(sorted.len());
    for a in sorted {
        match out.last_mut() {
            Some(p) if p.agent == a.agent && p.kind == a.kind && a.start - p.end <= gap => {
                p.end = p.end.max(a.end);
            }
            _ => out.push(a),
        }
    }
    out.sort_by(|a, b| {
        a.start
            .total_cmp(&b.start)
            .then((a.agent, a.kind).cmp(&(b.agent, b.kind)))
    });
    out
}

#[cfg(test)]
mod obstacle_field_tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::sim::{run, World};

    fn formation_metrics(far: usize) -> FormationMetrics {
        let mut text = String::from(
            "[simulation]\nduration = 30.0\n[reference]\nkind = \"line\"\nvelocity = [0.0, 1.0, 0.0]\n[planner]\n\
             [[obstacles]]\ncenter = [4.0, 15.0, 0.0]\nradius = 2.0\n",
        );
        for k in 0..far {
            text.push_str(&format!(
                "[[obstacles]]\ncenter = [{}.0, 500.0, 0.0]\nradius = 1.0\n",
                10 * k
            ));
        }
        let s = Scenario::from_toml(&text).expect("valid");
        let f = &s.variants[0].file;
        let mut w = World::new(f.world_setup());
        let mut m = MetricsObserver::new(f.metrics, f.bounds(), Some(f.obstacles.clone()));
        run(&mut w, f.steps(), &mut [&mut m]).expect("runs");
        m.into_summary().expect("done").agents[0]
            .formation
            .clone()
            .expect("planner")
    }

    #[test]
    fn indexed_metrics_match_exact_ones_near_and_leave_far_obstacles_unknown() {
        let exact = formation_metrics(3); // 4 obstacles: every distance tracked
        let indexed = formation_metrics(80); // 81 obstacles: only those within pair_range
        assert_eq!(
            exact.min_obstacle_surface_distance[0],
            indexed.min_obstacle_surface_distance[0]
        );
        assert_eq!(
            exact.min_obstacle_center_distance[0],
            indexed.min_obstacle_center_distance[0]
        );
        assert!(
            exact.min_obstacle_surface_distance[0] < 5.0,
            "the agent passes close"
        );
        assert!(exact.min_obstacle_center_distance[1].is_finite());
        assert!(
            indexed.min_obstacle_center_distance[1].is_infinite(),
            "far obstacle left unknown"
        );
    }
}
