//! The plants the batched kernel steps, lane-wise, behind one small interface
//! ([`LanePlant`]): the block code reads the kinematics of a block and asks for the
//! plant part of the state derivative; everything else (filter, planner, RBF weights)
//! is the same for every plant. A plant slots in as a variant of [`LanePlant`] with its
//! two methods.

use super::lanes::{F, V3};
use super::rigid::RigidPlant;
use super::vmath;
use crate::math::Vec3;
use crate::plant::{Actuation, Kinematics, Plant, VehicleParams};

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

/// A plant the batched kernel steps.
#[derive(Debug, Clone, Copy)]
pub enum LanePlant {
    /// The paper's model (eq 7–10), state `[P, Ṗ, A, Ȧ]`.
    Paper(PaperPlant),
    /// The rigid body with thrust rotors (spec §2), state `[P, Ṗ, q, ω, f]`.
    Rigid(RigidPlant),
}

impl LanePlant {
    /// The lane-wise form of `plant`, or why there is none.
    pub fn new(plant: &dyn Plant) -> Result<Self, &'static str> {
        if let Some(p) = plant.as_paper() {
            Ok(Self::Paper(PaperPlant::new(&p.params)))
        } else if let Some(b) = plant.as_rigid() {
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
            Self::Paper(p) => p.derivative(x, u, f, dx),
            Self::Rigid(b) => b.derivative(x, u, f, dx),
        }
    }
}

/// R(A)e₃ for ZYX Euler angles (`plant::thrust_direction`, eq 12).
#[inline(always)]
pub fn thrust_direction<const W: usize>(a: &V3<W>) -> V3<W> {
    let (sphi, cphi) = vmath::sin_cos(a.x);
    let (sth, cth) = vmath::sin_cos(a.y);
    let (spsi, cpsi) = vmath::sin_cos(a.z);
    V3::new(
        cpsi * sth * cphi + spsi * sphi,
        spsi * sth * cphi - cpsi * sphi,
        cth * cphi,
    )
}

/// The flown paper plant's constants (`PaperQuadrotor::derivative`, eq 7–10).
#[derive(Debug, Clone, Copy)]
pub struct PaperPlant {
    /// m of the flown vehicle.
    pub mass: f64,
    /// G = [0, 0, g].
    pub g: Vec3,
    /// K = k/m.
    pub k: Vec3,
}

impl PaperPlant {
    /// From the flown parameters.
    pub fn new(p: &VehicleParams) -> Self {
        Self {
            mass: p.mass,
            g: Vec3::new(0.0, 0.0, p.gravity),
            k: p.drag_per_mass(),
        }
    }

    /// P̈ = −G + (T/m) R(A)e₃ − K∘Ṗ + F (eq 7).
    #[inline(always)]
    pub fn acceleration<const W: usize>(
        &self,
        vel: &V3<W>,
        att: &V3<W>,
        thrust: F<W>,
        f: &V3<W>,
    ) -> V3<W> {
        V3::splat(&-self.g)
            .plus(&thrust_direction(att).scale(thrust / self.mass))
            .minus(&V3::splat(&self.k).cmul(vel))
            .plus(f)
    }

    /// [Ṗ, P̈, Ȧ, τ] (eq 7, 9–10).
    #[inline(always)]
    fn derivative<const W: usize>(&self, x: &[F<W>], u: &ActLanes<W>, f: &V3<W>, dx: &mut [F<W>]) {
        let x: &[F<W>; 12] = x.try_into().expect("the paper plant has 12 states");
        let dx: &mut [F<W>; 12] = dx.try_into().expect("the paper plant has 12 states");
        let vel = V3::at(x, 3);
        let acc = self.acceleration(&vel, &V3::at(x, 6), u.thrust, f);
        vel.put(dx, 0);
        acc.put(dx, 3);
        V3::at(x, 9).put(dx, 6);
        u.tau.put(dx, 9);
    }
}
