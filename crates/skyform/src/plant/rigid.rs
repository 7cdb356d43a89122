//! Beyond the paper (docs/model.md §2.4): a rigid body with quaternion attitude, body rates ω,
//! J ω̇ = τ_b − ω × Jω, four rotors in a "+" layout with first-order motor lag and thrust
//! limits.
//!
//! The controllers are unchanged: they still command a thrust T and an angular
//! acceleration τ of the Euler angles A (eq 9–10). At the start of each step
//! [`Plant::hold`] maps that command to rotor thrusts through the Euler-rate kinematics
//! and J (ω̇_d = W(A)τ + Ẇ(A, Ȧ)Ȧ, τ_b = J ω̇_d + ω × Jω, the known coupling terms) and
//! the inverse mixer; the rotor commands are held over the step. With no lag and no limits
//! this reproduces the paper's Ä = τ up to the hold; lag, limits and a realistic J are what
//! the paper's controller does not model.

use super::body::{BodyDynamics, Rotors};
use super::{Actuation, Kinematics, NominalModel, Plant, VehicleParams};
use crate::aerodynamics::GroundEffect;
use crate::math::Vec3;
use nalgebra::{Matrix3, Quaternion, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// Rotor parameters of the rigid-body plant. Rotors 1–4 sit at +x, +y, −x, −y at arm
/// length `vehicle.arm`; 1 and 3 spin one way, 2 and 4 the other.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RotorParams {
    /// Yaw torque per newton of rotor thrust κ (m). \[choice\] 0.016.
    pub yaw_coefficient: f64,
    /// First-order motor time constant (s); 0 = rotors follow their command at once.
    /// \[choice\] 0.
    pub time_constant: f64,
    /// Smallest rotor thrust (N); `None` = unlimited (a rotor may push down). \[choice\] none.
    pub min_thrust: Option<f64>,
    /// Largest rotor thrust (N); `None` = unlimited. \[choice\] none.
    pub max_thrust: Option<f64>,
    /// Thrust coefficient k_η (N/(rad/s)²), rotor-speed model only: T_i = k_η ω_i².
    /// \[choice\] 5e-6 (px4-quadx).
    pub thrust_coefficient: f64,
    /// Yaw-moment coefficient k_m (N·m/(rad/s)²), rotor-speed model only: Q_i = d_i k_m ω_i².
    /// \[choice\] 1e-7 (px4-quadx).
    pub moment_coefficient: f64,
    /// Lowest rotor speed ω_min (rad/s), rotor-speed model only. \[choice\] 0.
    pub min_speed: f64,
    /// Highest rotor speed ω_max (rad/s), rotor-speed model only. \[choice\] 1000.
    pub max_speed: f64,
    /// Rotor hub positions (x, y) in the body frame (m), rotor-speed model only; `None` =
    /// an X at radial distance `vehicle.arm`: (+ℓ, +ℓ), (+ℓ, −ℓ), (−ℓ, −ℓ), (−ℓ, +ℓ),
    /// ℓ = arm/√2 (RotorPy's crazyflie/hummingbird order).
    pub positions: Option<[[f64; 2]; 4]>,
    /// Spin directions d_i = ±1 (+1: reaction torque along +z_B), rotor-speed model only.
    /// \[choice\] [1, −1, 1, −1].
    pub directions: [f64; 4],
    /// Allocation of the rotor-speed model: `"plain"` (A⁻¹ then clip each rotor, as
    /// RotorPy) or `"prioritised"` (roll/pitch, then collective, then yaw). \[choice\] plain.
    pub allocation: crate::plant::allocation::AllocationMode,
}

impl Default for RotorParams {
    fn default() -> Self {
        Self {
            yaw_coefficient: 0.016,
            time_constant: 0.0,
            min_thrust: None,
            max_thrust: None,
            thrust_coefficient: 5e-6,
            moment_coefficient: 1e-7,
            min_speed: 0.0,
            max_speed: 1000.0,
            positions: None,
            directions: [1.0, -1.0, 1.0, -1.0],
            allocation: Default::default(),
        }
    }
}

impl RotorParams {
    /// A rotor command clamped to the limits.
    fn clamp(&self, f: f64) -> f64 {
        let f = self.min_thrust.map_or(f, |lo| f.max(lo));
        self.max_thrust.map_or(f, |hi| f.min(hi))
    }
}

/// The rigid-body quadrotor. State layout:
/// `[P(3), Ṗ(3), q(4: w, x, y, z; body → inertial), ω(3, body), f(4, rotor thrusts)]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidQuadrotor {
    /// Mass, gravity, drag, inertia J, arm length and rotors of the flown vehicle
    /// ([`VehicleParams::actual`]).
    pub params: VehicleParams,
    /// What the controller is told ([`VehicleParams::nominal`]).
    pub known: NominalModel,
    /// The inertia the rotor allocation assumes (the nominal J).
    pub known_inertia: Vec3,
    /// The thrust gain near the ground (docs/model.md §17.1); `None`: none.
    pub ground_effect: Option<GroundEffect>,
}

pub(super) fn v3(x: &[f64], i: usize) -> Vec3 {
    Vec3::new(x[i], x[i + 1], x[i + 2])
}

pub(super) fn put(dx: &mut [f64], i: usize, v: &Vec3) {
    dx[i..i + 3].copy_from_slice(v.as_slice());
}

/// W(A): body rates from Euler rates, ω = W Ȧ (ZYX, A = [φ, θ, ψ]).
pub(crate) fn euler_to_body(a: &Vec3) -> Matrix3<f64> {
    let (sp, cp) = a.x.sin_cos();
    let (st, ct) = a.y.sin_cos();
    Matrix3::new(1.0, 0.0, -st, 0.0, cp, sp * ct, 0.0, -sp, cp * ct)
}

/// Ẇ(A, Ȧ).
pub(crate) fn euler_to_body_rate(a: &Vec3, ad: &Vec3) -> Matrix3<f64> {
    let (sp, cp) = a.x.sin_cos();
    let (st, ct) = a.y.sin_cos();
    let (pd, td) = (ad.x, ad.y);
    Matrix3::new(
        0.0,
        0.0,
        -ct * td,
        0.0,
        -sp * pd,
        cp * ct * pd - sp * st * td,
        0.0,
        -cp * pd,
        -sp * ct * pd - cp * st * td,
    )
}

/// Kinematics of a state `[P, Ṗ, q(w, x, y, z), ω, …]` (the rigid-body layout).
pub(crate) fn body_kinematics(x: &[f64]) -> Kinematics {
    let (roll, pitch, yaw) = RigidQuadrotor::attitude(x).euler_angles();
    let attitude = Vec3::new(roll, pitch, yaw);
    let w = euler_to_body(&attitude);
    // Ȧ = W⁻¹ω; W is singular at 90° pitch, where the run is stopped as diverged
    let attitude_rate = w
        .try_inverse()
        .map_or(Vec3::repeat(f64::NAN), |wi| wi * v3(x, 10));
    Kinematics {
        position: v3(x, 0),
        velocity: v3(x, 3),
        attitude,
        attitude_rate,
    }
}

/// The body torque that gives the Euler-angle acceleration τ in state `x` (rigid-body
/// layout) with inertia `j`: ω̇_d = W τ + Ẇ Ȧ, τ_b = J ω̇_d + ω × Jω.
pub(super) fn body_torque(x: &[f64], j: &Vec3, tau: &Vec3) -> Vec3 {
    let k = body_kinematics(x);
    let omega = v3(x, 10);
    let wd = euler_to_body(&k.attitude) * tau
        + euler_to_body_rate(&k.attitude, &k.attitude_rate) * k.attitude_rate;
    j.component_mul(&wd) + omega.cross(&j.component_mul(&omega))
}

impl RigidQuadrotor {
    /// A rigid-body plant.
    pub fn new(params: VehicleParams) -> Self {
        Self {
            params: params.actual(),
            known: params.nominal(),
            known_inertia: Vec3::from(params.inertia),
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

    fn rotors(&self) -> &RotorParams {
        &self.params.rotors
    }

    /// The flown body's derivative (thrust rotors).
    pub fn dynamics(&self) -> BodyDynamics {
        BodyDynamics::new(
            &self.params,
            Rotors::Thrust {
                arm: self.params.arm,
                yaw_coefficient: self.rotors().yaw_coefficient,
            },
        )
        .with_ground_effect(self.ground_effect)
    }

    pub(super) fn attitude(x: &[f64]) -> UnitQuaternion<f64> {
        UnitQuaternion::from_quaternion(Quaternion::new(x[6], x[7], x[8], x[9]))
    }

    /// Rotor thrusts for total thrust `t` and body torque `tau` (the inverse mixer).
    pub fn allocate(&self, t: f64, tau: &Vec3) -> [f64; 4] {
        let l = self.params.arm;
        let (a, b, c) = (t / 4.0, tau.x / (2.0 * l), tau.y / (2.0 * l));
        let d = tau.z / (4.0 * self.rotors().yaw_coefficient);
        [a - c + d, a + b - d, a + c + d, a - b - d]
    }

    /// Total thrust and body torque produced by rotor thrusts `f` (the mixer,
    /// [`BodyDynamics::wrench`]).
    pub fn mix(&self, f: &[f64; 4]) -> (f64, Vec3) {
        let (t, tau) = self.dynamics().wrench(f);
        (t, tau.into())
    }
}

impl Plant for RigidQuadrotor {
    fn dim(&self) -> usize {
        17
    }

    fn init(&self, k: &Kinematics, x: &mut [f64]) {
        put(x, 0, &k.position);
        put(x, 3, &k.velocity);
        let (a, ad) = (k.attitude, k.attitude_rate);
        let q = UnitQuaternion::from_euler_angles(a.x, a.y, a.z);
        x[6..10].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        put(x, 10, &(euler_to_body(&a) * ad));
        // rotors start at hover thrust
        let hover = self.params.mass * self.params.gravity / 4.0;
        x[13..17].fill(self.rotors().clamp(hover));
    }

    fn kinematics(&self, x: &[f64]) -> Kinematics {
        body_kinematics(x)
    }

    fn hold(&self, x: &[f64], u: &Actuation) -> Actuation {
        // the allocation is part of the controller: it uses the nominal J
        let tau_b = body_torque(x, &self.known_inertia, &u.tau);
        let demand = self.allocate(u.thrust, &tau_b);
        let rotors = demand.map(|f| self.rotors().clamp(f));
        Actuation {
            rotors,
            rotor_demand: demand.iter().fold(0.0, |m, f| m.max(f.abs())),
            rotor_clamped: rotors != demand,
            ..*u
        }
    }

    fn derivative(&self, x: &[f64], u: &Actuation, f_ext: &Vec3, dx: &mut [f64]) {
        self.dynamics()
            .derivative(x, &u.rotors, &(*f_ext).into(), dx);
    }

    fn nominal(&self) -> NominalModel {
        self.known
    }

    fn as_rigid(&self) -> Option<&RigidQuadrotor> {
        Some(self)
    }

    fn body(&self) -> Option<BodyDynamics> {
        Some(self.dynamics())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> RigidQuadrotor {
        RigidQuadrotor::new(VehicleParams::default())
    }

    #[test]
    fn mixer_and_allocation_are_inverse() {
        let b = body();
        let tau = Vec3::new(0.3, -0.2, 0.05);
        let f = b.allocate(12.0, &tau);
        let (t, back) = b.mix(&f);
        assert!((t - 12.0).abs() < 1e-12);
        assert!((back - tau).norm() < 1e-12, "{back:?}");
    }

    #[test]
    fn euler_state_round_trips_and_hover_is_an_equilibrium() {
        let b = body();
        let k = Kinematics {
            position: Vec3::new(1.0, 2.0, 3.0),
            velocity: Vec3::new(0.1, 0.0, -0.2),
            attitude: Vec3::new(0.2, -0.3, 1.1),
            attitude_rate: Vec3::new(0.5, -0.4, 0.3),
        };
        let mut x = [0.0; 17];
        b.init(&k, &mut x);
        let r = b.kinematics(&x);
        assert!((r.attitude - k.attitude).norm() < 1e-12, "{:?}", r.attitude);
        assert!((r.attitude_rate - k.attitude_rate).norm() < 1e-12);
        // the thrust direction is the paper's R(A)e₃
        let dir = RigidQuadrotor::attitude(&x) * Vec3::z();
        assert!((dir - super::super::thrust_direction(&k.attitude)).norm() < 1e-12);

        let mut x = [0.0; 17];
        b.init(&Kinematics::at_rest(Vec3::zeros()), &mut x);
        let u = b.hold(&x, &Actuation::new(1.1 * 9.81, Vec3::zeros()));
        let mut dx = [1.0; 17];
        b.derivative(&x, &u, &Vec3::zeros(), &mut dx);
        assert!(dx.iter().all(|d| d.abs() < 1e-12), "{dx:?}");
    }

    #[test]
    fn hold_reports_the_demand_and_the_clamp() {
        let mut p = VehicleParams::default();
        p.rotors.min_thrust = Some(0.0);
        p.rotors.max_thrust = Some(8.0);
        let b = RigidQuadrotor::new(p);
        let mut x = [0.0; 17];
        b.init(&Kinematics::at_rest(Vec3::zeros()), &mut x);
        let hover = b.hold(&x, &Actuation::new(1.1 * 9.81, Vec3::zeros()));
        assert!(!hover.rotor_clamped && (hover.rotor_demand - 1.1 * 9.81 / 4.0).abs() < 1e-12);
        // 100 rad/s² of roll with J = 1.22: τ_b = 122 N·m, ±290 N on rotors 2 and 4
        let roll = b.hold(&x, &Actuation::new(1.1 * 9.81, Vec3::new(100.0, 0.0, 0.0)));
        assert!(roll.rotor_clamped && roll.rotor_demand > 280.0, "{roll:?}");
        assert!(roll.rotors.iter().all(|f| (0.0..=8.0).contains(f)));
    }

    #[test]
    fn held_command_gives_the_commanded_euler_acceleration() {
        let b = body();
        let k = Kinematics {
            position: Vec3::zeros(),
            velocity: Vec3::zeros(),
            attitude: Vec3::new(0.3, 0.2, -0.5),
            attitude_rate: Vec3::new(0.7, -0.4, 0.9),
        };
        let mut x = [0.0; 17];
        b.init(&k, &mut x);
        let tau = Vec3::new(2.0, -1.0, 0.5);
        let u = b.hold(&x, &Actuation::new(11.0, tau));
        // Ä by finite difference of Ȧ over a tiny Euler step
        let h = 1e-7;
        let mut dx = [0.0; 17];
        b.derivative(&x, &u, &Vec3::zeros(), &mut dx);
        let x2: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + h * d).collect();
        let add = (b.kinematics(&x2).attitude_rate - k.attitude_rate) / h;
        assert!((add - tau).norm() < 1e-5, "{add:?}");
    }

    #[test]
    fn torque_free_tumbling_keeps_energy_and_a_unit_quaternion() {
        let p = VehicleParams {
            inertia: [0.01, 0.02, 0.03],
            ..Default::default()
        };
        let b = RigidQuadrotor::new(p);
        let mut x = [0.0; 17];
        b.init(&Kinematics::at_rest(Vec3::zeros()), &mut x);
        x[10..13].copy_from_slice(&[1.0, 5.0, 0.5]);
        // zero net torque: hold equal rotor thrusts
        let u = Actuation {
            rotors: [1.0; 4],
            ..Actuation::new(0.0, Vec3::zeros())
        };
        let energy = |x: &[f64]| {
            let w = v3(x, 10);
            0.5 * (0.01 * w.x * w.x + 0.02 * w.y * w.y + 0.03 * w.z * w.z)
        };
        let e0 = energy(&x);
        let mut s = crate::sim::rk4::Rk4Scratch::new(17);
        for k in 0..10_000 {
            crate::sim::rk4::rk4_step(&mut x, k as f64 * 1e-3, 1e-3, &mut s, |_, x, dx| {
                b.derivative(x, &u, &Vec3::zeros(), dx)
            });
        }
        let qn = (x[6] * x[6] + x[7] * x[7] + x[8] * x[8] + x[9] * x[9]).sqrt();
        assert!((qn - 1.0).abs() < 1e-9, "|q| = {qn}");
        assert!((energy(&x) / e0 - 1.0).abs() < 1e-9, "energy drift");
    }

    #[test]
    fn open_loop_it_flies_like_the_paper_model_under_a_held_command() {
        use crate::plant::PaperQuadrotor;
        use crate::sim::rk4::{rk4_step, Rk4Scratch};
        let p = VehicleParams {
            inertia: [0.0123, 0.0123, 0.0224],
            ..Default::default()
        };
        let (paper, rigid) = (PaperQuadrotor::new(p), RigidQuadrotor::new(p));
        let start = Kinematics::at_rest(Vec3::zeros());
        let (mut xp, mut xr) = ([0.0; 12], [0.0; 17]);
        paper.init(&start, &mut xp);
        rigid.init(&start, &mut xr);
        let (mut sp, mut sr) = (Rk4Scratch::new(12), Rk4Scratch::new(17));
        let dt = 1e-3;
        for k in 0..2000 {
            let t = k as f64 * dt;
            let u = Actuation::new(
                11.0 + (3.0 * t).sin(),
                Vec3::new((2.0 * t).sin(), 0.5 * (1.5 * t).cos(), 0.3),
            );
            rk4_step(&mut xp, t, dt, &mut sp, |_, x, dx| {
                paper.derivative(x, &u, &Vec3::zeros(), dx)
            });
            let held = rigid.hold(&xr, &u);
            rk4_step(&mut xr, t, dt, &mut sr, |_, x, dx| {
                rigid.derivative(x, &held, &Vec3::zeros(), dx)
            });
        }
        let (a, b) = (paper.kinematics(&xp), rigid.kinematics(&xr));
        // they differ only by the hold of the coupling terms within each step (measured
        // 3e-4 rad after 2 s)
        assert!(
            (a.attitude - b.attitude).norm() < 1e-3,
            "{:?} vs {:?}",
            a.attitude,
            b.attitude
        );
        assert!(
            (a.position - b.position).norm() < 1e-3,
            "{:?} vs {:?}",
            a.position,
            b.position
        );
        assert!(
            a.attitude.norm() > 0.5,
            "the attitude really moved: {:?}",
            a.attitude
        );
    }
}
