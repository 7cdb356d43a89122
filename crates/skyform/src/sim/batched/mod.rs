//! The batched kernel (`simulation.kernel = "batched"`): agents in blocks of [`L`] = 8
//! lanes, structure of arrays, evaluated lane-wise — the PTSMC position and attitude laws,
//! the RBF estimator, the command filter, the paper plant and the RK4 stages; the
//! reference, planner, disturbance, thrust extraction and checks run per lane through the
//! scalar code.
//!
//! The same source is compiled three times — for AVX-512, for AVX2 and for the baseline
//! (SSE2 on x86-64) — and the fastest the CPU has is chosen at run time. Every operation is
//! lane-wise IEEE arithmetic without fused multiply-add, so the three give identical bits
//! (tested): outputs do not depend on the machine. They differ from the scalar kernel's
//! only through [`vmath`]'s `powf`/`exp`/`sin_cos` (≤ 1 ulp from glibc, tested), which
//! moves positions by ≤ 1e-9 m over the paper's runs (tests/batched.rs).
//!
//! Supported: the paper plant, RK4, PTSMC position and attitude laws, with or without the
//! RBF estimator and the planner, any disturbance, guard and filter start. Anything else
//! — and any step with commands from outside ([`super::External`]) — runs on the scalar
//! kernel; [`super::World::kernel`] says which kernel runs and why.

pub mod lanes;
mod laws;
mod step;
pub mod vmath;

pub use lanes::L;

use crate::control::{AttitudeLaw, PositionLaw, PtsmcPosition};
use crate::plant::NominalModel;
use crate::sim::{IntegratorKind, WorldSetup};
use laws::{Manifold, PaperPlant, Rbf};
pub(super) use step::{advance_block, evaluate_block, Buffers, Ctx, EvalBlock};

/// The instruction set a batched kernel runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Isa {
    /// AVX-512 F/DQ/VL: one block per register.
    Avx512,
    /// AVX2: two registers per block.
    Avx2,
    /// The build's baseline (SSE2 on x86-64).
    Portable,
}

impl Isa {
    /// The fastest this CPU has.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512dq")
                && std::is_x86_feature_detected!("avx512vl")
            {
                return Isa::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") {
                return Isa::Avx2;
            }
        }
        Isa::Portable
    }

    /// Whether this CPU can run it.
    pub fn available(self) -> bool {
        match self {
            Isa::Portable => true,
            Isa::Avx2 => Isa::detect() != Isa::Portable,
            Isa::Avx512 => Isa::detect() == Isa::Avx512,
        }
    }

    /// "avx512", "avx2" or "portable".
    pub fn name(self) -> &'static str {
        match self {
            Isa::Avx512 => "avx512",
            Isa::Avx2 => "avx2",
            Isa::Portable => "portable",
        }
    }
}

/// The batched kernel's constants for one world.
#[derive(Debug, Clone)]
pub struct Batched {
    position: Manifold,
    position_gains: PtsmcPosition,
    attitude: Manifold,
    model: NominalModel,
    plant: PaperPlant,
    omega: f64,
    rbf: Option<Rbf>,
    isa: Isa,
}

impl Batched {
    /// The kernel for `setup`, or why it cannot step it.
    pub fn new(setup: &WorldSetup) -> Result<Self, &'static str> {
        let Some(plant) = setup.plant.as_paper() else {
            return Err("the batched kernel steps the paper plant only");
        };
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
        if c.governor.is_some() {
            return Err("the batched kernel has no reference governor");
        }
        Ok(Self {
            position: Manifold::position(&position_gains),
            position_gains,
            attitude: Manifold::attitude(&attitude),
            model: plant.known,
            plant: PaperPlant::new(&plant.params),
            omega: c.filter.omega,
            rbf: c.estimator.as_ref().map(Rbf::new),
            isa: Isa::detect(),
        })
    }

    /// The instruction set in use.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// Runs on `isa` from now on (for tests and benchmarks); refused when this CPU lacks it.
    pub fn set_isa(&mut self, isa: Isa) -> bool {
        if isa.available() {
            self.isa = isa;
        }
        self.isa == isa
    }
}

/// Generates `$name`, which runs `$body` compiled for the instruction set of `cx.kernel`.
macro_rules! dispatched {
    ($name:ident => $body:ident ($cx:ident: $cxt:ty $(, $arg:ident: $ty:ty)*) -> $ret:ty) => {
        #[inline]
        #[allow(unsafe_code)]
        pub(super) fn $name($cx: $cxt $(, $arg: $ty)*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2")]
            fn avx512($cx: $cxt $(, $arg: $ty)*) -> $ret {
                $body($cx $(, $arg)*)
            }
            #[cfg(target_arch = "x86_64")]
            #[target_feature(enable = "avx2")]
            fn avx2($cx: $cxt $(, $arg: $ty)*) -> $ret {
                $body($cx $(, $arg)*)
            }
            match $cx.kernel.isa {
                // SAFETY: `Isa::Avx512` is only ever set by `Isa::detect` or by
                // `Batched::set_isa` after `Isa::available`, both of which checked the
                // CPU with `is_x86_feature_detected!` for every feature enabled above.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx512 => unsafe { avx512($cx $(, $arg)*) },
                // SAFETY: as above, for AVX2.
                #[cfg(target_arch = "x86_64")]
                Isa::Avx2 => unsafe { avx2($cx $(, $arg)*) },
                _ => $body($cx $(, $arg)*),
            }
        }
    };
}

dispatched!(evaluate => evaluate_block(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    nbr: &crate::planner::Neighbours<'_>,
    b: EvalBlock<'_>
) -> Option<crate::sim::Divergence>);

dispatched!(advance => advance_block(
    cx: &Ctx<'_>,
    buf: &mut Buffers,
    first: usize,
    xs: &mut [f64],
    held: &[crate::sim::world::Held],
    drive: &[f64]
) -> ());
