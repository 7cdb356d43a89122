//! The batched kernel (`simulation.kernel = "batched"`, the default): agents in blocks of
//! [`L`] = 8 lanes, structure of arrays, evaluated lane-wise — the PTSMC position and attitude laws, the RBF estimator, the
//! command filter, the plant ([`plant::LanePlant`]), the planner's held inter-agent term
//! from the neighbour grid ([`neighbours`]; the CBF rule's per-agent QP excepted), its Γ
//! at each stage and the RK4 stages; the neighbour-grid query itself, the reference, the
//! disturbance, thrust extraction and checks run per lane through the scalar code (the
//! metrics observer accumulates in lanes too: `metrics::tracking`). The agents a world's
//! count leaves over (all of them in a world of fewer than eight) step through the scalar
//! kernel's own per-agent code, so they get its bits: one agent in a vector block costs
//! what eight do, and its transcendentals' latency is not hidden by the other lanes.
//!
//! The same source is compiled three times — for AVX-512, for AVX2 and for the baseline
//! (SSE2 on x86-64) — and the fastest the CPU has is chosen at run time. Every operation is
//! lane-wise IEEE arithmetic without fused multiply-add, so the three give identical bits
//! (tested): outputs do not depend on the machine. They differ from the scalar kernel's
//! only through [`crate::math::vmath`]'s `powf`/`exp`/`sin_cos` (≤ 1 ulp from glibc, tested), which
//! moves positions by ≤ 1e-9 m over the paper's and the swarm's runs (tests/batched.rs).
//!
//! Supported: the paper plant and the rigid body with thrust rotors ([`rigid`]), RK4,
//! PTSMC position and attitude laws, with or without the
//! RBF estimator and the planner, any disturbance, guard and filter start. Anything else
//! — and any step with commands from outside ([`super::External`]) — runs on the scalar
//! kernel; [`super::World::kernel`] says which kernel runs and why.

mod neighbours;
mod planner;
pub mod plant;
pub mod rigid;
mod step;

pub use crate::math::lanes::L;

use crate::control::ptsmc::{AttitudePtsmcLaw, PositionPtsmcLaw};
use crate::control::{AttitudeLaw, PositionLaw};
use crate::estimator::RbfNetwork;
use crate::plant::NominalModel;
use crate::sim::agent::{advance_agent, evaluate_agent, Held};
use crate::sim::{Divergence, IntegratorKind, WorldSetup};
use plant::LanePlant;
use step::{advance_block, evaluate_block};
pub(super) use step::{Buffers, Ctx, EvalBlock};

pub use crate::math::isa::Isa;

/// The batched kernel's constants for one world.
#[derive(Debug, Clone)]
pub struct Batched {
    position: PositionPtsmcLaw,
    attitude: AttitudePtsmcLaw,
    model: NominalModel,
    plant: LanePlant,
    omega: f64,
    rbf: Option<RbfNetwork>,
    isa: Isa,
    /// the agents outside full blocks run in lanes too (blocks of 4, 2, 1), not through
    /// the scalar code (tests and benchmarks)
    narrow: bool,
    /// the widest block used (8 unless a test narrows it)
    max_width: usize,
}

impl Batched {
    /// The kernel for `setup`, or why it cannot step it.
    pub fn new(setup: &WorldSetup) -> Result<Self, &'static str> {
        let plant = LanePlant::new(&*setup.plant)?;
        if setup.integrator.kind != IntegratorKind::Rk4 {
            return Err("the batched kernel integrates with RK4 only");
        }
        let c = &setup.controller;
        let PositionLaw::Ptsmc(position_gains) = c.position else {
            return Err("the batched kernel has the PTSMC position law only");
        };
        let AttitudeLaw::Ptsmc(attitude) = c.attitude else {
            return Err("the batched kernel has the PTSMC attitude law only");
        };
        if c.estimator.as_ref().is_some_and(|n| n.axes().len() != 1) {
            return Err("the batched kernel estimates f_z only");
        }
        if setup.sensing.is_some() {
            return Err("the batched kernel has no sensors or state estimation");
        }
        if c.governor.is_some() {
            return Err("the batched kernel has no reference governor");
        }
        if setup.agents.iter().any(|a| a.on_received) {
            return Err("the batched kernel flies the shared reference only");
        }
        Ok(Self {
            position: position_gains.law(),
            attitude: attitude.law(),
            model: setup.plant.nominal(),
            plant,
            omega: c.filter.omega,
            rbf: c.estimator.clone(),
            isa: Isa::detect(),
            narrow: false,
            max_width: L,
        })
    }

    /// The instruction set in use.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Steps every agent in lanes, in blocks of at most `w` lanes (8, 4, 2 or 1), from now
    /// on (for tests and benchmarks: results are the same bits at every width); refused
    /// for other `w`.
    pub fn set_max_width(&mut self, w: usize) -> bool {
        let ok = matches!(w, 1 | 2 | 4 | 8);
        if ok {
            self.max_width = w;
            self.narrow = true;
        }
        ok
    }

    /// Runs on `isa` from now on (for tests and benchmarks); refused when this CPU lacks it.
    pub fn set_isa(&mut self, isa: Isa) -> bool {
        if isa.available() {
            self.isa = isa;
        }
        self.isa == isa
    }
}

/// Generates `$name`, which runs `$body` compiled for the instruction set of `cx.kernel`:
/// the one place the batched kernel's code is instantiated per instruction set (a full
/// block of [`L`] lanes; narrower blocks, which only tests ask for, run the baseline
/// build, with the same bits). Unit tests build the baseline only.
macro_rules! dispatched {
    ($name:ident => $body:ident ($cx:ident: $cxt:ty $(, $arg:ident: $ty:ty)*) -> $ret:ty) => {
        #[inline]
        #[allow(unsafe_code)]
        fn $name($cx: $cxt $(, $arg: $ty)*) -> $ret {
            #[cfg(all(target_arch = "x86_64", not(test)))]
            #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2")]
            fn avx512($cx: $cxt $(, $arg: $ty)*) -> $ret {
                $body($cx $(, $arg)*)
            }
            #[cfg(all(target_arch = "x86_64", not(test)))]
            #[target_feature(enable = "avx2")]
            fn avx2($cx: $cxt $(, $arg: $ty)*) -> $ret {
                $body($cx $(, $arg)*)
            }
            match $cx.kernel.isa {
                // SAFETY: `Isa::Avx512` is only ever set by `Isa::detect` or by
                // `Batched::set_isa` after `Isa::available`, both of which checked the
                // CPU with `is_x86_feature_detected!` for every feature enabled above.
                #[cfg(all(target_arch = "x86_64", not(test)))]
                Isa::Avx512 => unsafe { avx512($cx $(, $arg)*) },
                // SAFETY: as above, for AVX2.
                #[cfg(all(target_arch = "x86_64", not(test)))]
                Isa::Avx2 => unsafe { avx2($cx $(, $arg)*) },
                _ => $body($cx $(, $arg)*),
            }
        }
    };
}

/// The control chain of up to [`L`] agents: a full block lane-wise, fewer per agent
/// through the scalar kernel's own code (`agent::evaluate_agent`) — a vector block costs
/// as much for one agent as for eight, and glibc's transcendentals have the shorter
/// latency (measured: docs/performance.md). Returns the divergence of the lowest agent.
#[inline(always)]
pub(super) fn evaluate(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>,
) -> Option<Divergence> {
    if b.held.len() == L && cx.kernel.max_width == L {
        return evaluate_full(cx, buf, nbr, b);
    }
    if cx.kernel.narrow {
        return evaluate_blocks(cx, buf, nbr, b);
    }
    let (dim, stride) = (cx.layout.dim, cx.nodes.max(1));
    let mut first_dead = None;
    for (k, ((x, held), (drive, sample))) in
        b.xs.chunks(dim)
            .zip(b.held.iter_mut())
            .zip(b.drive.chunks_mut(stride).zip(b.samples.iter_mut()))
            .enumerate()
    {
        let dead = evaluate_agent(
            cx.setup,
            cx.layout,
            nbr,
            b.first + k,
            cx.t,
            x,
            held,
            &mut drive[..cx.nodes],
            sample,
            None,
            None,
        );
        first_dead = first_dead.or(dead);
    }
    first_dead
}

/// One RK4 step of up to [`L`] agents: a full block lane-wise, fewer per agent through
/// the scalar kernel's own code (`agent::advance_agent`), as [`evaluate`].
#[inline(always)]
pub(super) fn advance(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    first: usize,
    xs: &mut [f64],
    held: &[Held],
    drive: &[f64],
) {
    if held.len() == L && cx.kernel.max_width == L {
        return advance_full(cx, buf, first, xs, held, drive);
    }
    if cx.kernel.narrow {
        return advance_blocks(cx, buf, first, xs, held, drive);
    }
    let (dim, stride) = (cx.layout.dim, cx.nodes.max(1));
    for (k, x) in xs.chunks_mut(dim).enumerate() {
        let d = &drive[k * stride..k * stride + cx.nodes];
        let i = first + k;
        advance_agent(
            cx.setup,
            cx.layout,
            i,
            cx.t,
            x,
            &held[k],
            d,
            &mut buf.scratch,
        );
    }
}

/// The width of the next narrow block of `n` agents: the largest of 4, 2, 1 that
/// fits (at most `max`).
#[inline(always)]
fn width(n: usize, max: usize) -> usize {
    match n.min(max) {
        4.. => 4,
        2.. => 2,
        _ => 1,
    }
}

/// Up to [`L`] agents in lanes, in blocks of the widths [`width`] gives (the baseline
/// build: only tests ask for narrow blocks).
#[inline(never)]
fn evaluate_blocks(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>,
) -> Option<Divergence> {
    let (dim, stride) = (cx.layout.dim, cx.nodes.max(1));
    let n = b.held.len();
    let mut first_dead = None;
    let mut at = 0;
    while at < n {
        let w = width(n - at, cx.kernel.max_width);
        let sub = EvalBlock {
            first: b.first + at,
            xs: &b.xs[at * dim..(at + w) * dim],
            held: &mut b.held[at..at + w],
            drive: &mut b.drive[at * stride..(at + w) * stride],
            samples: &mut b.samples[at..at + w],
        };
        let dead = match w {
            4 => evaluate_block::<4>(cx, &mut buf.w4, nbr, sub),
            2 => evaluate_block::<2>(cx, &mut buf.w2, nbr, sub),
            _ => evaluate_block::<1>(cx, &mut buf.w1, nbr, sub),
        };
        first_dead = first_dead.or(dead);
        at += w;
    }
    first_dead
}

/// One RK4 step of up to [`L`] agents in lanes, in blocks of the widths [`width`] gives
/// (the baseline build).
#[inline(never)]
fn advance_blocks(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    first: usize,
    xs: &mut [f64],
    held: &[Held],
    drive: &[f64],
) {
    let (dim, stride) = (cx.layout.dim, cx.nodes.max(1));
    let n = held.len();
    let mut at = 0;
    while at < n {
        let w = width(n - at, cx.kernel.max_width);
        let (xs, held) = (&mut xs[at * dim..(at + w) * dim], &held[at..at + w]);
        let drive = &drive[at * stride..(at + w) * stride];
        let first = first + at;
        match w {
            4 => advance_block::<4>(cx, &mut buf.w4, first, xs, held, drive),
            2 => advance_block::<2>(cx, &mut buf.w2, first, xs, held, drive),
            _ => advance_block::<1>(cx, &mut buf.w1, first, xs, held, drive),
        }
        at += w;
    }
}

/// A full block of [`L`] agents in lanes.
#[inline(always)]
fn evaluate_l(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>,
) -> Option<Divergence> {
    evaluate_block::<L>(cx, &mut buf.w8, nbr, b)
}

/// One RK4 step of a full block of [`L`] agents in lanes.
#[inline(always)]
fn advance_l(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    first: usize,
    xs: &mut [f64],
    held: &[Held],
    drive: &[f64],
) {
    advance_block::<L>(cx, &mut buf.w8, first, xs, held, drive)
}

dispatched!(evaluate_full => evaluate_l(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>
) -> Option<Divergence>);

dispatched!(advance_full => advance_l(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    first: usize,
    xs: &mut [f64],
    held: &[Held],
    drive: &[f64]
) -> ());
