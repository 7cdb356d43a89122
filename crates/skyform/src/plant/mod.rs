//! Quadrotor plants (docs/model.md §2).
//!
//! A plant owns a flat state vector and exposes the kinematics every controller reads
//! (P, Ṗ, A, Ȧ). Controllers never see the state layout, so a second plant (for example a
//! rigid body with quaternion attitude) can be added without touching them.

pub mod aero;
pub mod allocation;
pub mod body;
pub mod paper;
pub mod presets;
pub mod rigid;
pub mod rotor;

pub use aero::Aero;
pub use paper::PaperQuadrotor;
pub use presets::Preset;
pub use rigid::{RigidQuadrotor, RotorParams};
pub use rotor::RotorSpeedQuadrotor;

use crate::math::{Real, Vec3, V3};
use serde::{Deserialize, Serialize};

/// What a controller measures: position, velocity, Euler attitude `[φ, θ, ψ]` (ZYX) and its rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Position P in the inertial frame (m).
    pub position: Vec3,
    /// Velocity Ṗ (m/s).
    pub velocity: Vec3,
    /// Attitude A = [roll φ, pitch θ, yaw ψ] (rad).
    pub attitude: Vec3,
    /// Attitude rate Ȧ (rad/s).
    pub attitude_rate: Vec3,
}

impl Kinematics {
    /// At rest and level at `position`.
    pub fn at_rest(position: Vec3) -> Self {
        Self {
            position,
            velocity: Vec3::zeros(),
            attitude: Vec3::zeros(),
            attitude_rate: Vec3::zeros(),
        }
    }
}

/// The commands a plant accepts, held over one integration step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// Collective thrust T (N).
    pub thrust: f64,
    /// Attitude command τ: angular acceleration of A (rad/s²), eq 9–10.
    pub tau: Vec3,
    /// Rotor thrust commands (N), filled in by [`Plant::hold`] for plants that have rotors
    /// (zero otherwise).
    pub rotors: [f64; 4],
    /// Largest |rotor thrust| the allocation asked for, before the limits (N; 0 without rotors).
    pub rotor_demand: f64,
    /// A rotor command was clamped to its limits.
    pub rotor_clamped: bool,
}

impl Actuation {
    /// A command of thrust `thrust` and attitude acceleration `tau`, not yet allocated.
    pub fn new(thrust: f64, tau: Vec3) -> Self {
        Self {
            thrust,
            tau,
            rotors: [0.0; 4],
            rotor_demand: 0.0,
            rotor_clamped: false,
        }
    }
}

/// Which plant model flies the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantModel {
    /// The paper's model, eq 7–10 (Ä = τ).
    #[default]
    Paper,
    /// Beyond the paper: a rigid body with quaternion attitude and four rotors
    /// ([`RigidQuadrotor`]).
    RigidBody,
    /// Beyond the paper: the rigid body with RotorPy's rotor-speed model (lag on rotor
    /// speed, thrust k_η ω², rotor positions; [`RotorSpeedQuadrotor`]).
    RotorSpeed,
}

/// Physical parameters of one quadrotor (paper §4 values by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// An airframe whose parameters are the base of this table ([`Preset`];
    /// docs/model.md §10.1). Default none (the paper's vehicle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub preset: Option<Preset>,
    /// Mass m (kg). Paper: 1.1.
    pub mass: f64,
    /// Gravity g (m/s²). Paper: 9.81.
    pub gravity: f64,
    /// Drag coefficients k_x, k_y, k_z (N·s/m); the model uses K = k/m. Paper: 0.1 each.
    pub drag: [f64; 3],
    /// Principal inertia J (kg·m²). Paper: 1.22 each (unused by the paper model, where Ä = τ).
    pub inertia: [f64; 3],
    /// Arm length l (m). Paper: 0.21 (unused by the paper model).
    pub arm: f64,
    /// The plant model. Default: the paper's.
    pub model: PlantModel,
    /// Beyond the paper: RotorPy's aerodynamic model of the airframe (`[vehicle.aero]`,
    /// rotor-speed model only; docs/model.md §10.14). A preset carries its airframe's
    /// coefficients; off by default. Written back only when on.
    #[serde(skip_serializing_if = "Aero::is_off")]
    pub aero: Aero,
    /// Rotors (used by the rigid-body model only).
    pub rotors: RotorParams,
    /// How the flown vehicle differs from these parameters, which are what the controller
    /// knows (skyform's, for Monte Carlo model errors). Default: no difference.
    pub mismatch: Mismatch,
}

/// Scale factors of the flown plant's true parameters over the nominal ones the controller
/// uses (`[vehicle.mismatch]`, beyond the paper): the plant flies mass × `mass`,
/// inertia × `inertia` and drag × `drag`, while the position law, thrust extraction and
/// rotor allocation keep using `vehicle.mass`, `vehicle.inertia` and `vehicle.drag`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Mismatch {
    /// True mass / nominal mass. Default 1.
    pub mass: f64,
    /// True inertia / nominal inertia (rigid-body model only). Default 1.
    pub inertia: f64,
    /// True drag / nominal drag. Default 1.
    pub drag: f64,
}

impl Default for Mismatch {
    fn default() -> Self {
        Self {
            mass: 1.0,
            inertia: 1.0,
            drag: 1.0,
        }
    }
}

impl Default for VehicleParams {
    fn default() -> Self {
        Self {
            preset: None,
            mass: 1.1,
            gravity: 9.81,
            drag: [0.1, 0.1, 0.1],
            inertia: [1.22, 1.22, 1.22],
            arm: 0.21,
            model: PlantModel::Paper,
            aero: Aero::default(),
            rotors: RotorParams::default(),
            mismatch: Mismatch::default(),
        }
    }
}

impl VehicleParams {
    /// Drag per unit mass, K = [k_x, k_y, k_z]/m (1/s), eq 7.
    pub fn drag_per_mass(&self) -> Vec3 {
        Vec3::from(self.drag) / self.mass
    }

    /// The parameters of the vehicle actually flown: the nominal ones scaled by
    /// [`Mismatch`] (and no further mismatch).
    ///
    /// ```
    /// use skyform::plant::VehicleParams;
    /// let mut v = VehicleParams::default();
    /// v.mismatch.mass = 1.2;
    /// assert_eq!(v.actual().mass, 1.1 * 1.2);
    /// assert_eq!(v.nominal().mass, 1.1);
    /// ```
    pub fn actual(&self) -> Self {
        let m = self.mismatch;
        Self {
            mass: self.mass * m.mass,
            drag: self.drag.map(|d| d * m.drag),
            inertia: self.inertia.map(|j| j * m.inertia),
            mismatch: Mismatch::default(),
            ..*self
        }
    }

    /// The plant these parameters describe.
    pub fn plant(&self) -> std::sync::Arc<dyn Plant> {
        self.plant_with(None)
    }

    /// The plant these parameters describe, its thrust multiplied by the ground-effect
    /// gain `g` (docs/model.md §17.1) when given.
    pub fn plant_with(
        &self,
        g: Option<crate::aerodynamics::GroundEffect>,
    ) -> std::sync::Arc<dyn Plant> {
        use std::sync::Arc;
        match self.model {
            PlantModel::Paper => Arc::new(PaperQuadrotor::new(*self).with_ground_effect(g)),
            PlantModel::RigidBody => Arc::new(RigidQuadrotor::new(*self).with_ground_effect(g)),
            PlantModel::RotorSpeed => {
                Arc::new(RotorSpeedQuadrotor::new(*self).with_ground_effect(g))
            }
        }
    }

    /// What the controllers assume about the vehicle (everything but the disturbance and
    /// the [`Mismatch`]).
    pub fn nominal(&self) -> NominalModel {
        NominalModel {
            mass: self.mass,
            gravity: self.gravity,
            drag_per_mass: self.drag_per_mass(),
            thrust_range: self.thrust_range(),
        }
    }

    /// Total thrust range [4 f_min, 4 f_max] (N) the rotors can give: k_η ω² at the speed
    /// limits for the rotor-speed model, the rotor thrust limits for the rigid body,
    /// unbounded for the paper's model.
    pub fn thrust_range(&self) -> (f64, f64) {
        let r = &self.rotors;
        match self.model {
            PlantModel::Paper => (f64::NEG_INFINITY, f64::INFINITY),
            PlantModel::RigidBody => (
                r.min_thrust.map_or(f64::NEG_INFINITY, |f| 4.0 * f),
                r.max_thrust.map_or(f64::INFINITY, |f| 4.0 * f),
            ),
            PlantModel::RotorSpeed => {
                let k = r.thrust_coefficient;
                (
                    4.0 * k * r.min_speed * r.min_speed,
                    4.0 * k * r.max_speed * r.max_speed,
                )
            }
        }
    }
}

/// The model knowledge a position controller uses to cancel known terms (eq 30).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NominalModel {
    /// Mass m (kg).
    pub mass: f64,
    /// Gravity g (m/s²).
    pub gravity: f64,
    /// K = k/m (1/s).
    pub drag_per_mass: Vec3,
    /// Total thrust range (N) of the rotors ([`VehicleParams::thrust_range`]).
    pub thrust_range: (f64, f64),
}

impl NominalModel {
    /// G = [0, 0, g].
    pub fn gravity_vector(&self) -> Vec3 {
        Vec3::new(0.0, 0.0, self.gravity)
    }
}

/// A quadrotor plant with a flat state vector.
pub trait Plant: Send + Sync {
    /// Length of this plant's state vector.
    fn dim(&self) -> usize;
    /// Writes the state that has kinematics `k` into `x` (length [`Plant::dim`]).
    fn init(&self, k: &Kinematics, x: &mut [f64]);
    /// Reads the kinematics from a state vector.
    fn kinematics(&self, x: &[f64]) -> Kinematics;
    /// What the plant holds over the coming step for the controller's command `u`, issued
    /// in state `x` (zero-order hold). The paper's model holds `u` itself; a plant with
    /// rotors allocates them here.
    fn hold(&self, x: &[f64], u: &Actuation) -> Actuation {
        let _ = x;
        *u
    }
    /// What the plant holds over the coming step for rotor speed commands `w` (rad/s)
    /// given from outside ([`crate::sim::External::Rotors`]), clipped to its limits;
    /// `None` for a plant without rotor speeds.
    fn hold_speeds(&self, w: &[f64; 4]) -> Option<Actuation> {
        let _ = w;
        None
    }
    /// Time derivative of the state under actuation `u` and external acceleration `f_ext`
    /// (the unknown disturbance F, m/s²), written into `dx`.
    fn derivative(&self, x: &[f64], u: &Actuation, f_ext: &Vec3, dx: &mut [f64]);
    /// [`Plant::derivative`] in air moving at `wind` (m/s, inertial). A plant with an
    /// aerodynamic model ([`Plant::reads_wind`]) acts on its airspeed Ṗ − w; the others
    /// ignore `wind`, which reaches them through `f_ext` as drag.
    fn derivative_in_wind(
        &self,
        x: &[f64],
        u: &Actuation,
        f_ext: &Vec3,
        wind: &Vec3,
        dx: &mut [f64],
    ) {
        let _ = wind;
        self.derivative(x, u, f_ext, dx);
    }
    /// Whether [`Plant::derivative_in_wind`] reads the wind.
    fn reads_wind(&self) -> bool {
        false
    }
    /// What a controller is allowed to know about this plant.
    fn nominal(&self) -> NominalModel;
    /// This plant as the paper's model, if it is one (the batched kernel steps it).
    fn as_paper(&self) -> Option<&PaperQuadrotor> {
        None
    }
    /// This plant as the rigid body with thrust rotors, if it is one (the batched kernel
    /// steps it too).
    fn as_rigid(&self) -> Option<&RigidQuadrotor> {
        None
    }
    /// The rigid-body derivative of this plant, if it is a rigid body (thrust rotors or
    /// rotor speeds): the batched kernel steps it in lanes.
    fn body(&self) -> Option<body::BodyDynamics> {
        None
    }
}

/// Direction of the thrust in the inertial frame, R(A)·e₃ for ZYX Euler angles (eq 12).
#[inline]
pub fn thrust_direction(attitude: &Vec3) -> Vec3 {
    thrust_direction_of(&V3::from(*attitude)).into()
}

/// R(A)e₃ for ZYX Euler angles (eq 12), for one agent or a block.
#[inline(always)]
pub fn thrust_direction_of<R: Real>(a: &V3<R>) -> V3<R> {
    let (sphi, cphi) = a.x.sin_cos();
    let (sth, cth) = a.y.sin_cos();
    let (spsi, cpsi) = a.z.sin_cos();
    V3::new(
        cpsi * sth * cphi + spsi * sphi,
        spsi * sth * cphi - cpsi * sphi,
        cth * cphi,
    )
}
