//! Aerodynamic interaction (ours, docs/model.md §17): the thrust gain of a rotor near the
//! ground plane ([`ground`], Cheeseman & Bennett 1955) and the wake of a vehicle acting on
//! the vehicles below it ([`downwash`], the model of gym-pybullet-drones, Panerati et al.
//! 2021). Both are off unless their table is written (`[aerodynamics.ground_effect]`,
//! `[aerodynamics.downwash]`).

pub mod downwash;
pub mod ground;

pub use downwash::{Downwash, DownwashFile};
pub use ground::{GroundEffect, GroundEffectFile};

use serde::{Deserialize, Serialize};

/// `[aerodynamics]`: the rotor radius both models read, and the models.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AerodynamicsFile {
    /// Rotor (propeller) radius R (m). Default `metrics.propeller_radius`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotor_radius: Option<f64>,
    /// The thrust gain near the ground (`[aerodynamics.ground_effect]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ground_effect: Option<GroundEffectFile>,
    /// The wake acting on vehicles below (`[aerodynamics.downwash]`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub downwash: Option<DownwashFile>,
}
