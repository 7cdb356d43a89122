//! The plants the batched kernel steps, lane-wise, behind one small interface
//! ([`LanePlant`]): the block code reads the kinematics of a block and asks for the
//! plant part of the state derivative; everything else (filter, planner, RBF weights)
//! is the same for every plant. A plant slots in as a variant of [`LanePlant`] with its
//! two methods.

use super::rigid::RigidPlant;
use crate::math::lanes::{F, V3};
use crate::plant::paper::PaperDynamics;
use crate::plant::{Actuation, Kinematics, Plant};

/// The kinematics of a block in lanes.
#[derive(Debug, Clone, Copy)]
pub struct KinLanes<const W: usize> {
    /// P.
    pub position: V3<W>,
    /// Ṗ.
    pub velocity: V3<W>,
    /// A (ZYX Euler angles).
    pub attitude: V3<W>,
    /// Ȧ.
    pub attitude_rate: V3<W>,
}

impl<const W: usize> KinLanes<W> {
    /// Lane `k`.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Kinematics {
        Kinematics {
            position: self.position.lane(k),
            velocity: self.velocity.lane(k),
            attitude: self.attitude.lane(k),
            attitude_rate: self.attitude_rate.lane(k),
        }
    }
}

/// What a block holds over a step ([`Actuation`] in lanes).
#[derive(Debug, Clone, Copy)]
pub struct ActLanes<const W: usize> {
    /// T (N).
    pub thrust: F<W>,
    /// τ.
    pub tau: V3<W>,
    /// Rotor thrust commands (N; zero for plants without rotors).
    pub rotors: [F<W>; 4],
}

impl<const W: usize> ActLanes<W> {
    /// The held actuations of the block's `W` agents.
    #[inline(always)]
    pub fn gather(act: impl Fn(usize) -> Actuation) -> Self {
        let mut a = Self {
            thrust: F::zero(),
            tau: V3::zero(),
            rotors: [F::zero(); 4],
        };
        for k in 0..W {
            let u = act(k);
            a.thrust.0[k] = u.thrust;
            a.tau.set_lane(k, &u.tau);
            for (r, v) in a.rotors.iter_mut().zip(u.rotors) {
                r.0[k] = v;
            }
        }
        a
    }
}

/// A plant the batched kernel steps (one per kernel, so the variants' sizes do not matter).
#[derive(Debug, Clone, Copy)]
#[allow(clippy::large_enum_variant)]
pub enum LanePlant {
    /// The paper's model (eq 7–10), state `[P, Ṗ, A, Ȧ]`.
    Paper(PaperDynamics),
    /// The rigid body (thrust rotors or rotor speeds), state `[P, Ṗ, q, ω, r]`.
    Rigid(RigidPlant),
}

impl LanePlant {
    /// The lane-wise form of `plant`, or why there is none.
    pub fn new(plant: &dyn Plant) -> Result<Self, &'static str> {
        if let Some(p) = plant.as_paper() {
            Ok(Self::Paper(p.dynamics()))
        } else if let Some(b) = plant.body() {
            if b.has_aero() {
                return Err("the batched kernel has no airframe aerodynamics (vehicle.aero)");
            }
            Ok(Self::Rigid(RigidPlant::new(b)))
        } else {
            Err("the batched kernel steps the paper plant and the rigid body only")
        }
    }

    /// The kinematics of a block's plant state `x` (`Plant::kinematics`, lane-wise).
    #[inline(always)]
    pub fn kinematics<const W: usize>(&self, x: &[F<W>]) -> KinLanes<W> {
        match self {
            Self::Paper(_) => KinLanes {
                position: V3::at(x, 0),
                velocity: V3::at(x, 3),
                attitude: V3::at(x, 6),
                attitude_rate: V3::at(x, 9),
            },
            Self::Rigid(b) => b.kinematics(x),
        }
    }

    /// The plant part of the derivative under `u` and external acceleration `f`
    /// (`Plant::derivative`, lane-wise), written into `dx`.
    #[inline(always)]
    pub fn derivative<const W: usize>(
        &self,
        x: &[F<W>],
        u: &ActLanes<W>,
        f: &V3<W>,
        dx: &mut [F<W>],
    ) {
        match self {
            Self::Paper(p) => p.derivative(x, u.thrust, &u.tau, f, dx),
            Self::Rigid(b) => b.derivative(x, u, f, dx),
        }
    }
}
