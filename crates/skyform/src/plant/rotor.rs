//! Beyond the paper (docs/model.md §2.5): a rigid body flown by four rotors modelled as RotorPy
//! 3.0.0's `Multirotor` (its aerodynamic terms with `[vehicle.aero]`, [`super::aero`]) — a first-order lag on each rotor
//! *speed* toward its held, clipped command, ω̇_i = (ω_c,i − ω_i)/τ_m, thrust k_η ω_i²
//! along +z_B and yaw moment d_i k_m ω_i² from the lagged speeds, rotors anywhere in the
//! body x–y plane ([`crate::plant::allocation::Mixer`]).
//!
//! Like [`super::RigidQuadrotor`], [`Plant::hold`] turns the controller's (T, τ) into a
//! body torque with the nominal J, allocates rotor thrusts (plain A⁻¹ as RotorPy, or
//! prioritised) and commands ω_c,i = sign(f_i)√(|f_i|/k_η) clipped to [ω_min, ω_max]
//! (`multirotor.py:234`, `quadrotor_control.py:159-162`).

use super::body::{BodyDynamics, Rotors};
use super::rigid::{body_kinematics, body_torque, RigidQuadrotor};
use super::{Actuation, Kinematics, NominalModel, Plant, VehicleParams};
use crate::aerodynamics::GroundEffect;
use crate::math::Vec3;
use crate::plant::allocation::{AllocationMode, Mixer};

/// The rotor-speed quadrotor. State layout (17):
/// `[P(3), Ṗ(3), q(4: w, x, y, z; body → inertial), ω(3, body), ω_1..ω_4 (rad/s)]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorSpeedQuadrotor {
    /// The flown vehicle ([`VehicleParams::actual`]).
    pub params: VehicleParams,
    /// What the controller is told.
    pub known: NominalModel,
    /// The inertia the allocation assumes (nominal J).
    pub known_inertia: Vec3,
    /// The airframe's mixer (κ = k_m/k_η).
    pub mixer: Mixer,
    /// The flown body's derivative (rotor speeds through the mixer).
    pub body: BodyDynamics,
}

/// Rotor positions of `p` (explicit, or an X at radial distance `arm`).
pub fn rotor_positions(p: &VehicleParams) -> [[f64; 2]; 4] {
    p.rotors.positions.unwrap_or_else(|| {
        let l = p.arm * std::f64::consts::FRAC_1_SQRT_2;
        [[l, l], [l, -l], [-l, -l], [-l, l]]
    })
}

/// The mixer of `p`'s rotors, `None` if its allocation matrix is singular.
pub fn mixer_of(p: &VehicleParams) -> Option<Mixer> {
    let r = &p.rotors;
    Mixer::new(
        &rotor_positions(p),
        &r.directions,
        r.moment_coefficient / r.thrust_coefficient,
    )
}

impl RotorSpeedQuadrotor {
    /// A rotor-speed plant; `params` must have passed scenario validation (an invertible
    /// mixer, positive k_η).
    pub fn new(params: VehicleParams) -> Self {
        let mixer = mixer_of(&params).expect("the rotor geometry is validated by the scenario");
        let flown = params.actual();
        let body = BodyDynamics::new(
            &flown,
            Rotors::Speed {
                mixer: mixer.forward(),
                thrust_coefficient: flown.rotors.thrust_coefficient,
            },
        );
        Self {
            params: flown,
            known: params.nominal(),
            known_inertia: Vec3::from(params.inertia),
            mixer,
            body,
        }
    }

    /// This plant with the thrust gain `g` near the ground.
    pub fn with_ground_effect(self, g: Option<GroundEffect>) -> Self {
        Self {
            body: self.body.with_ground_effect(g),
            ..self
        }
    }

    /// Hover thrust per rotor m g / 4 (N) and hover rotor speed √(m g / 4 k_η) (rad/s) of
    /// the flown vehicle.
    ///
    /// ```
    /// use skyform::plant::{presets::Preset, RotorSpeedQuadrotor};
    /// let (f, w) = RotorSpeedQuadrotor::new(Preset::Px4Quadx.params()).hover();
    /// assert!((f - 9.81 / 4.0).abs() < 1e-12 && (w - 700.357).abs() < 1e-3);
    /// ```
    pub fn hover(&self) -> (f64, f64) {
        let f = self.params.mass * self.params.gravity / 4.0;
        (f, (f / self.params.rotors.thrust_coefficient).sqrt())
    }

    fn speed_command(&self, f: f64) -> f64 {
        let r = &self.params.rotors;
        (f.signum() * (f.abs() / r.thrust_coefficient).sqrt()).clamp(r.min_speed, r.max_speed)
    }
}

impl Plant for RotorSpeedQuadrotor {
    fn dim(&self) -> usize {
        17
    }

    fn init(&self, k: &Kinematics, x: &mut [f64]) {
        // the rigid body's layout, then rotors at hover speed
        RigidQuadrotor::new(VehicleParams {
            model: super::PlantModel::RigidBody,
            ..self.params
        })
        .init(k, x);
        let w = self.speed_command(self.hover().0);
        x[13..17].fill(w);
    }

    fn kinematics(&self, x: &[f64]) -> Kinematics {
        body_kinematics(x)
    }

    fn hold(&self, x: &[f64], u: &Actuation) -> Actuation {
        let tau_b = body_torque(x, &self.known_inertia, &u.tau);
        let r = &self.params.rotors;
        let demand = self.mixer.allocate(u.thrust, &tau_b);
        let f = match r.allocation {
            AllocationMode::Plain => demand,
            AllocationMode::Prioritised => {
                let (lo, hi) = (r.min_speed, r.max_speed);
                let k = r.thrust_coefficient;
                self.mixer
                    .allocate_prioritised(u.thrust, &tau_b, k * lo * lo, k * hi * hi)
                    .thrusts
            }
        };
        let rotors = f.map(|f| self.speed_command(f));
        let exact = demand.map(|f| f.signum() * (f.abs() / r.thrust_coefficient).sqrt());
        Actuation {
            rotors,
            rotor_demand: demand.iter().fold(0.0, |m, f| m.max(f.abs())),
            rotor_clamped: rotors != exact,
            ..*u
        }
    }

    fn hold_speeds(&self, w: &[f64; 4]) -> Option<Actuation> {
        let r = &self.params.rotors;
        let rotors = w.map(|w| w.clamp(r.min_speed, r.max_speed));
        let f = rotors.map(|w| r.thrust_coefficient * w * w);
        // reported as T = Σ k_η ω_c² and τ = J⁻¹ M_B of the commanded speeds (body axes)
        let (thrust, m_b) = self.mixer.mix(&f);
        Some(Actuation {
            thrust,
            tau: m_b.component_div(&Vec3::from(self.params.inertia)),
            rotors,
            rotor_demand: f.iter().fold(0.0, |m, f| m.max(f.abs())),
            rotor_clamped: rotors != *w,
        })
    }

    fn derivative(&self, x: &[f64], u: &Actuation, f_ext: &Vec3, dx: &mut [f64]) {
        self.body.derivative(x, &u.rotors, &(*f_ext).into(), dx);
    }

    fn derivative_in_wind(
        &self,
        x: &[f64],
        u: &Actuation,
        f_ext: &Vec3,
        wind: &Vec3,
        dx: &mut [f64],
    ) {
        self.body
            .derivative_in_wind(x, &u.rotors, &(*f_ext).into(), &(*wind).into(), dx);
    }

    fn reads_wind(&self) -> bool {
        self.body.has_aero()
    }

    fn nominal(&self) -> NominalModel {
        self.known
    }

    fn body(&self) -> Option<BodyDynamics> {
        Some(self.body)
    }
}
