//! The closed-loop simulation (docs/model.md §9.1): a [`World`] of agents stepped with RK4 (or, as an
//! accuracy check, adaptive Dormand–Prince) under a zero-order hold on the control, and an
//! [`executor`] that hands each step to observers.
//!
//! One step of one agent, following the data flow of docs/model.md §1.3:
//! reference → planner → position control (+ RBF estimate) → thrust and A_d → command
//! filter → attitude control → plant. The control is evaluated once from the state at
//! the start of the step ([`World::evaluate`]); then plant, filter, planner and RBF
//! weights advance together over the step ([`World::advance`]).

mod agent;
pub mod batched;
pub mod columns;
pub mod contact;
pub mod dopri;
pub mod executor;
mod external;
pub mod rk4;
pub mod stepped;
mod world;

pub use executor::{run, Observer, Outcome, SimError, StepView};
pub use external::External;
pub use world::World;

use crate::control::{AttitudeLaw, CommandFilter, CommandGuard, PositionLaw};
use crate::disturbance::Disturbance;
use crate::estimator::RbfNetwork;
use crate::math::Vec3;
use crate::planner::{Apf, VfMode};
use crate::plant::{Kinematics, Plant};
use crate::reference::{RefPoint, Reference};
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The control chain shared by every agent of a world.
#[derive(Debug, Clone)]
pub struct ControllerSetup {
    /// Position law.
    pub position: PositionLaw,
    /// Attitude law.
    pub attitude: AttitudeLaw,
    /// Command guard applied to U.
    pub guard: CommandGuard,
    /// Command filter giving A_d, Ȧ_d, Ä_d.
    pub filter: CommandFilter,
    /// Optional RBF estimate of f_z.
    pub estimator: Option<RbfNetwork>,
    /// Desired yaw ψ_d (rad). Paper: 0.
    pub yaw_d: f64,
    /// Beyond the paper: the reference governor that starts the plan at the vehicle.
    pub governor: Option<crate::control::Governor>,
    /// What PX4's normalised thrust and torque are on this airframe (docs/model.md
    /// §10.13): set when the attitude law is `px4`.
    pub airframe: Option<crate::control::px4::Airframe>,
}

/// One agent: its reference (with formation offset), initial state and disturbance.
#[derive(Debug, Clone)]
pub struct AgentSetup {
    /// The shared (leader) reference.
    pub reference: Reference,
    /// This agent's offset from it (the offset at t = 0 when `shape` moves it).
    pub offset: Vec3,
    /// The formation changes of a waypoint mission: this agent's offset over time,
    /// replacing the constant `offset` (docs/model.md §16.3). `None`: constant.
    pub shape: Option<Arc<crate::reference::OffsetPath>>,
    /// A follower flying on the leader's received state (`formation.reference =
    /// "received"`, docs/model.md §13.1) instead of the shared reference.
    pub on_received: bool,
    /// Initial kinematics.
    pub initial: Kinematics,
    /// The unknown disturbance acting on this agent.
    pub disturbance: Disturbance,
}

impl AgentSetup {
    /// ξ_r of this agent at time t on the shared reference.
    pub fn reference_at(&self, t: f64) -> RefPoint {
        self.offset_from(self.reference.eval(t), t)
    }

    /// ξ_r at time t on `anchor` (docs/model.md §13.1).
    pub fn reference_on(&self, anchor: &Anchor, t: f64) -> RefPoint {
        match *anchor {
            Anchor::Curve => self.reference_at(t),
            Anchor::Leader {
                p,
                v,
                t: t0,
                moving,
            } => {
                let p = if moving { p + v * (t - t0) } else { p };
                let a = Vec3::zeros();
                self.offset_from(RefPoint { p, v, a }, t)
            }
            Anchor::Start => RefPoint {
                p: self.initial.position,
                v: Vec3::zeros(),
                a: Vec3::zeros(),
            },
        }
    }

    /// `base` (the leader's point) shifted by this agent's offset at time t.
    fn offset_from(&self, base: RefPoint, t: f64) -> RefPoint {
        match &self.shape {
            None => base.offset(&self.offset),
            Some(path) => base.shifted(path.eval(t)),
        }
    }
}

/// What an agent's ξ_r is built on over one step (docs/model.md §13.1).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Anchor {
    /// The shared reference curve.
    #[default]
    Curve,
    /// The leader's position `p` and velocity `v` as this follower knows them at the
    /// step's start `t`; `moving`: the position moves on at `v` over the step (an ideal
    /// link or `hold = "extrapolate"`), else it is held.
    Leader {
        /// Position (m).
        p: Vec3,
        /// Velocity (m/s).
        v: Vec3,
        /// The step's start (s).
        t: f64,
        /// Whether the position moves on at `v` within the step.
        moving: bool,
    },
    /// Nothing received from the leader yet: hold the start position.
    Start,
}

/// Bounds beyond which a run counts as diverged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Limits {
    /// Largest tracking error ‖P − ξ_d‖ (m). Default 1000.
    pub max_error: f64,
    /// Largest speed ‖Ṗ‖ (m/s). Default 1000.
    pub max_speed: f64,
    /// Largest |roll| or |pitch| (degrees); beyond 90° the airframe is upside down. Default 90.
    pub max_tilt_deg: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_error: 1e3,
            max_speed: 1e3,
            max_tilt_deg: 90.0,
        }
    }
}

/// How the state advances over one control interval (docs/model.md §9.1).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// One classical RK4 step per interval. \[choice\] default.
    #[default]
    Rk4,
    /// Adaptive Dormand–Prince 5(4) sub-steps to a tolerance (an accuracy check).
    Dopri5,
}

/// The integrator with its tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Integrator {
    /// Which method.
    pub kind: IntegratorKind,
    /// Tolerance (Dormand–Prince only).
    pub tolerance: dopri::Tolerance,
}

/// Buffers of either integrator, one per thread.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    rk4: rk4::Rk4Scratch,
    dopri: dopri::DopriScratch,
}

impl Scratch {
    /// Buffers for states of length `n`.
    pub fn new(n: usize) -> Self {
        Self {
            rk4: rk4::Rk4Scratch::new(n),
            dopri: dopri::DopriScratch::default(),
        }
    }
}

impl Integrator {
    /// Advances `x` from `t` by `dt`; `f(t, x, dx)` writes the derivative.
    #[inline]
    pub fn advance(
        &self,
        x: &mut [f64],
        t: f64,
        dt: f64,
        scratch: &mut Scratch,
        f: impl Fn(f64, &[f64], &mut [f64]),
    ) {
        match self.kind {
            IntegratorKind::Rk4 => rk4::rk4_step(x, t, dt, &mut scratch.rk4, f),
            IntegratorKind::Dopri5 => {
                dopri::dopri5_interval(x, t, dt, &self.tolerance, &mut scratch.dopri, f);
            }
        }
    }
}

/// Which code steps the agents (`simulation.kernel`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    /// Agent by agent: the reference implementation.
    Scalar,
    /// The default: blocks of eight agents in SIMD lanes ([`batched`]), the agents left
    /// over through the scalar code; configurations it does not support run on the
    /// scalar kernel ([`World::kernel`] says which ran and why).
    #[default]
    Batched,
}

/// Everything a world is built from.
#[derive(Clone)]
pub struct WorldSetup {
    /// Step dt (s).
    pub dt: f64,
    /// How the state advances over a step.
    pub integrator: Integrator,
    /// The plant model (shared by all agents).
    pub plant: Arc<dyn Plant>,
    /// The controller chain.
    pub controller: ControllerSetup,
    /// The formation planner; `None` makes ξ_d the reference itself (single-agent runs).
    pub planner: Option<Apf>,
    /// The agents.
    pub agents: Vec<AgentSetup>,
    /// Divergence bounds.
    pub limits: Limits,
    /// Advance agents in parallel (results are identical either way).
    pub parallel: bool,
    /// The kernel asked for.
    pub kernel: Kernel,
    /// The link between the agents' planners (`None`: ideal, every planner reads every
    /// other agent's state at the same instant) and the scenario seed of its draws.
    pub communication: Option<(crate::communication::CommunicationFile, u64)>,
    /// Collisions between bodies (ours, [`contact`]); `None`: bodies pass through each
    /// other.
    pub collisions: Option<contact::ContactSetup>,
    /// Sensors and state estimation (`None`: the controllers read the truth and no
    /// sensor is sampled).
    pub sensing: Option<crate::estimation::SensingSetup>,
    /// The wake of each vehicle acting on those below it (ours, docs/model.md §17.2);
    /// `None`: no downwash.
    pub downwash: Option<crate::aerodynamics::Downwash>,
}

/// Why a run stopped early.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Divergence {
    /// Time of the offending sample (s).
    pub t: f64,
    /// Agent index.
    pub agent: usize,
    /// What went wrong, e.g. "speed norm(v) (m/s)".
    pub quantity: String,
    /// Its value (may be NaN or inf).
    pub value: f64,
}

/// Everything observable about one agent at one instant (the start of a step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Agent index.
    pub agent: usize,
    /// Plant kinematics.
    pub kin: Kinematics,
    /// Reference ξ_r with derivatives.
    pub reference: RefPoint,
    /// Planned ξ_d, ξ̇_d, ξ̈_d (the controller's target).
    pub desired: RefPoint,
    /// Position error E = P − ξ_d.
    pub e: Vec3,
    /// Position sliding variable S.
    pub s: Vec3,
    /// Thrust acceleration U.
    pub u: Vec3,
    /// Thrust T (N).
    pub thrust: f64,
    /// Raw desired attitude A_d from eq 12 (rad).
    pub attitude_cmd: Vec3,
    /// Filtered desired attitude x_f, which the attitude loop tracks (rad).
    pub attitude_ref: Vec3,
    /// Attitude error against the filtered reference, A − x_f (rad).
    pub attitude_err: Vec3,
    /// Attitude command τ (rad/s²).
    pub tau: Vec3,
    /// True disturbance F (m/s²).
    pub disturbance: Vec3,
    /// Its estimate F̂ (m/s²).
    pub f_hat: Vec3,
    /// max_j |Ŵ_j| (0 without an estimator).
    pub weight_max: f64,
    /// The command guard changed the command.
    pub guarded: bool,
    /// The command as written was infeasible (u_z ≤ 0 or T = 0).
    pub infeasible: bool,
    /// Largest |rotor thrust| the plant's allocation asked for (N; 0 without rotors).
    pub rotor_demand: f64,
    /// A rotor command was clamped to its limits over the coming step.
    pub rotor_clamped: bool,
    /// Virtual forces active over the coming step.
    pub vf: VfMode,
}

impl Sample {
    /// A sample of zeros, agent 0 at rest at the origin (the buffers before the first
    /// evaluation; synthetic samples in tests).
    pub fn blank() -> Self {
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
}
