//! The paper's model (eq 7–10): translational dynamics with linear drag and an unknown
//! z force; the attitude loop is a double integrator Ä = τ.

use super::{thrust_direction_of, Actuation, Kinematics, NominalModel, Plant, VehicleParams};
use crate::aerodynamics::GroundEffect;
use crate::math::{Real, Vec3, V3};

/// The quadrotor of the paper. State layout: `[P(3), Ṗ(3), A(3), Ȧ(3)]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperQuadrotor {
    /// Physical parameters of the flown vehicle ([`VehicleParams::actual`]).
    pub params: VehicleParams,
    /// What the controller is told ([`VehicleParams::nominal`]).
    pub known: NominalModel,
    /// The thrust gain near the ground (docs/model.md §17.1); `None`: none.
    pub ground_effect: Option<GroundEffect>,
}

impl PaperQuadrotor {
    /// A paper-model plant with the given parameters (their mismatch applied to the
    /// flown vehicle only).
    pub fn new(params: VehicleParams) -> Self {
        Self {
            params: params.actual(),
            known: params.nominal(),
            ground_effect: None,
        }
    }

    /// This plant with the thrust gain `g` near the ground.
    pub fn with_ground_effect(self, g: Option<GroundEffect>) -> Self {
        Self {
            ground_effect: g,
            ..self
        }
    }

    /// The flown plant's constants.
    pub fn dynamics(&self) -> PaperDynamics {
        PaperDynamics {
            ground: self.ground_effect,
            ..PaperDynamics::new(&self.params)
        }
    }
}

fn v3(x: &[f64], i: usize) -> Vec3 {
    Vec3::new(x[i], x[i + 1], x[i + 2])
}

fn put(dx: &mut [f64], i: usize, v: &Vec3) {
    dx[i..i + 3].copy_from_slice(v.as_slice());
}

impl Plant for PaperQuadrotor {
    fn dim(&self) -> usize {
        12
    }

    fn init(&self, k: &Kinematics, x: &mut [f64]) {
        put(x, 0, &k.position);
        put(x, 3, &k.velocity);
        put(x, 6, &k.attitude);
        put(x, 9, &k.attitude_rate);
    }

    fn kinematics(&self, x: &[f64]) -> Kinematics {
        Kinematics {
            position: v3(x, 0),
            velocity: v3(x, 3),
            attitude: v3(x, 6),
            attitude_rate: v3(x, 9),
        }
    }

    fn derivative(&self, x: &[f64], u: &Actuation, f_ext: &Vec3, dx: &mut [f64]) {
        self.dynamics()
            .derivative(x, u.thrust, &u.tau.into(), &(*f_ext).into(), dx);
    }

    fn nominal(&self) -> NominalModel {
        self.known
    }

    fn as_paper(&self) -> Option<&PaperQuadrotor> {
        Some(self)
    }
}

/// The flown paper plant's constants (eq 7–10), for one agent or a block.
#[derive(Debug, Clone, Copy)]
pub struct PaperDynamics {
    /// m of the flown vehicle.
    pub mass: f64,
    /// G = [0, 0, g].
    pub g: Vec3,
    /// K = k/m.
    pub k: Vec3,
    /// The thrust gain near the ground (docs/model.md §17.1); `None`: none.
    pub ground: Option<GroundEffect>,
}

impl PaperDynamics {
    /// From the flown parameters.
    pub fn new(p: &VehicleParams) -> Self {
        Self {
            mass: p.mass,
            g: Vec3::new(0.0, 0.0, p.gravity),
            k: p.drag_per_mass(),
            ground: None,
        }
    }

    /// P̈ = −G + (T/m) R(A)e₃ − K∘Ṗ + F (eq 7, with U = (T/m) R(A)e₃ of eq 12).
    #[inline(always)]
    pub fn acceleration<R: Real>(&self, vel: &V3<R>, att: &V3<R>, thrust: R, f: &V3<R>) -> V3<R> {
        V3::splat(&-self.g)
            .plus(&thrust_direction_of(att).scale(thrust / self.mass))
            .minus(&V3::splat(&self.k).cmul(vel))
            .plus(f)
    }

    /// [Ṗ, P̈, Ȧ, τ] of the state `[P, Ṗ, A, Ȧ]` (eq 7, 9–10: Ä = τ), the thrust times the
    /// ground-effect gain at P_z when there is one (§17.1).
    #[inline(always)]
    pub fn derivative<R: Real>(&self, x: &[R], thrust: R, tau: &V3<R>, f: &V3<R>, dx: &mut [R]) {
        let x: &[R; 12] = x.try_into().expect("the paper plant has 12 states");
        let dx: &mut [R; 12] = dx.try_into().expect("the paper plant has 12 states");
        let vel = V3::at(x, 3);
        let thrust = match &self.ground {
            Some(g) => thrust * g.gain(x[2]),
            None => thrust,
        };
        let acc = self.acceleration(&vel, &V3::at(x, 6), thrust, f);
        vel.put(dx, 0);
        acc.put(dx, 3);
        V3::at(x, 9).put(dx, 6);
        tau.put(dx, 9);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_thrust_balances_gravity() {
        let q = PaperQuadrotor::new(VehicleParams::default());
        let mut x = [0.0; 12];
        q.init(&Kinematics::at_rest(Vec3::new(1.0, 2.0, 3.0)), &mut x);
        let u = Actuation::new(1.1 * 9.81, Vec3::zeros());
        let mut dx = [1.0; 12];
        q.derivative(&x, &u, &Vec3::zeros(), &mut dx);
        assert!(dx.iter().all(|d| d.abs() < 1e-12), "{dx:?}");
    }

    /// Near the ground the thrust m g / (T_IGE/T_OGE) hovers (docs/model.md §17.1).
    #[test]
    fn ground_effect_multiplies_the_thrust() {
        let g = crate::aerodynamics::GroundEffect::new(0.0, 0.127, None);
        let q = PaperQuadrotor::new(VehicleParams::default()).with_ground_effect(Some(g));
        let mut x = [0.0; 12];
        q.init(&Kinematics::at_rest(Vec3::new(0.0, 0.0, 0.3)), &mut x);
        let gain = 1.0 / (1.0 - (0.127f64 / 1.2).powi(2));
        let u = Actuation::new(1.1 * 9.81 / gain, Vec3::zeros());
        let mut dx = [1.0; 12];
        q.derivative(&x, &u, &Vec3::zeros(), &mut dx);
        assert!(dx.iter().all(|d| d.abs() < 1e-14), "{dx:?}");
        let u = Actuation::new(1.1 * 9.81, Vec3::zeros());
        q.derivative(&x, &u, &Vec3::zeros(), &mut dx);
        assert!((dx[5] - 9.81 * (gain - 1.0)).abs() < 1e-12, "{}", dx[5]);
    }

    #[test]
    fn drag_opposes_velocity() {
        let q = PaperQuadrotor::new(VehicleParams::default());
        let mut x = [0.0; 12];
        x[3] = 2.0;
        let u = Actuation::new(1.1 * 9.81, Vec3::zeros());
        let mut dx = [0.0; 12];
        q.derivative(&x, &u, &Vec3::zeros(), &mut dx);
        assert!((dx[3] + 0.1 / 1.1 * 2.0).abs() < 1e-12);
    }
}
