//! Controllers: the position loop (reference → thrust acceleration U), the extraction of
//! thrust and desired attitude from U, the command filter, and the attitude loop.
//!
//! Each loop is split into the *surface* (errors and sliding variable, which the RBF
//! estimator reads) and the *control* (which uses the estimate), so that one controller
//! serves with and without an estimator.

pub mod command;
pub mod filter;
pub mod ftsmc;
pub mod governor;
pub mod predefined;
pub mod ptsmc;
pub mod px4;
pub mod se3;
pub mod skyform;
pub mod state;

use crate::math::Vec3;
use crate::plant::{Kinematics, NominalModel};
use crate::reference::RefPoint;
use serde::{Deserialize, Serialize};

pub use command::{extract, Command, CommandGuard};
pub use filter::{CommandFilter, FilterStart};
pub use ftsmc::{FtsmcAttitude, FtsmcPosition};
pub use governor::Governor;
pub use ptsmc::{PredefinedTime, PtsmcAttitude, PtsmcPosition};
pub use px4::{Px4Attitude, Px4Position};
pub use se3::{Se3Attitude, Se3Position};
pub use skyform::{SkyformAttitude, SkyformPosition};
pub use state::{LawState, MAX_LAW_STATES};

/// Errors and sliding variable of one loop at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Tracking error E (actual − desired).
    pub e: Vec3,
    /// Its rate Ė.
    pub e_dot: Vec3,
    /// Sliding variable S.
    pub s: Vec3,
}

/// A position-loop law: from kinematics and the planned state ξ_d to U (eq 30).
pub trait PositionControl {
    /// Tracking errors and sliding variable.
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface;
    /// Thrust acceleration U (inertial, m/s²) given the surface and a disturbance estimate F̂.
    fn control(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
    ) -> Vec3;
    /// Convergence-time bound of this law (s): T_c1 + T_c2 for PTSMC, Polyakov's bound for FTSMC.
    fn settling_bound(&self) -> f64;
    /// Number of the law's own states (integrators, filters; [`LawState`]); 0 for a
    /// memoryless law.
    fn states(&self) -> usize {
        0
    }
    /// U for a law with states: reads them from `st` and writes the rates it holds over
    /// the step. A memoryless law is [`PositionControl::control`].
    fn control_with(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
        st: &mut LawState<'_>,
    ) -> Vec3 {
        let _ = st;
        self.control(model, s, k, d, f_hat)
    }
}

/// The reference an attitude law tracks: the command filter's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeTarget {
    /// Filtered desired attitude (rad).
    pub a: Vec3,
    /// Its rate (rad/s).
    pub a_dot: Vec3,
    /// Its acceleration (rad/s²).
    pub a_ddot: Vec3,
}

/// An attitude-loop law: from kinematics and the filtered attitude to τ (eq 53).
pub trait AttitudeControl {
    /// Tracking errors and sliding variable.
    fn surface(&self, k: &Kinematics, r: &AttitudeTarget) -> Surface;
    /// The angular-acceleration command τ.
    fn control(&self, s: &Surface, r: &AttitudeTarget) -> Vec3;
    /// Convergence-time bound (s): T_c3 + T_c4 for PTSMC.
    fn settling_bound(&self) -> f64;
}

/// Position law selected in a scenario: `kind = "ptsmc" | "ftsmc" | "se3" | "skyform" | "px4"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum PositionLaw {
    /// Predefined-time SMC (docs/model.md §4).
    Ptsmc(PtsmcPosition),
    /// Fixed-time SMC baseline (docs/model.md §8).
    Ftsmc(FtsmcPosition),
    /// Beyond the paper: the SE(3) controller's PD position loop (docs/model.md §10.4).
    Se3(Se3Position),
    /// Beyond the paper: skyform's predefined-time design for real airframes
    /// (docs/flight.md).
    Skyform(SkyformPosition),
    /// Beyond the paper: PX4's position and velocity loops (docs/model.md §10.13).
    Px4(Px4Position),
}

impl Default for PositionLaw {
    fn default() -> Self {
        PositionLaw::Ptsmc(PtsmcPosition::default())
    }
}

/// Attitude law selected in a scenario: `kind = "ptsmc" | "ftsmc" | "se3" | "skyform" | "px4"`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum AttitudeLaw {
    /// Predefined-time SMC (docs/model.md §6).
    Ptsmc(PtsmcAttitude),
    /// Fixed-time SMC baseline (docs/model.md §8).
    Ftsmc(FtsmcAttitude),
    /// Beyond the paper: the geometric SE(3) attitude loop (docs/model.md §10.4), which takes
    /// its target from the thrust acceleration U itself (the command filter is unused).
    Se3(Se3Attitude),
    /// Beyond the paper: skyform's PTSMC on SO(3) in body rates (docs/flight.md), which
    /// like SE(3) takes its target from U (the command filter is unused).
    Skyform(SkyformAttitude),
    /// Beyond the paper: PX4's attitude and rate loops (docs/model.md §10.13), which take
    /// their target from U (the command filter is unused).
    Px4(Px4Attitude),
}

impl Default for AttitudeLaw {
    fn default() -> Self {
        AttitudeLaw::Ptsmc(PtsmcAttitude::default())
    }
}

impl PositionLaw {
    fn inner(&self) -> &dyn PositionControl {
        match self {
            PositionLaw::Ptsmc(c) => c,
            PositionLaw::Ftsmc(c) => c,
            PositionLaw::Se3(c) => c,
            PositionLaw::Skyform(c) => c,
            PositionLaw::Px4(c) => c,
        }
    }
}

impl PositionControl for PositionLaw {
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface {
        self.inner().surface(k, d)
    }
    fn control(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
    ) -> Vec3 {
        self.inner().control(model, s, k, d, f_hat)
    }
    fn settling_bound(&self) -> f64 {
        self.inner().settling_bound()
    }
    fn states(&self) -> usize {
        self.inner().states()
    }
    fn control_with(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
        st: &mut LawState<'_>,
    ) -> Vec3 {
        self.inner().control_with(model, s, k, d, f_hat, st)
    }
}

impl PositionLaw {
    /// Writes the law's states at the start of a flight from the initial kinematics
    /// (`z` has [`PositionControl::states`] entries).
    pub fn initial_states(&self, k: &Kinematics, z: &mut [f64]) {
        match self {
            PositionLaw::Px4(_) => z.copy_from_slice(&Px4Position::initial(k)),
            _ => z.fill(0.0),
        }
    }
}

impl AttitudeLaw {
    /// Writes the law's states at the start of a flight (`z` has
    /// [`AttitudeLaw::states`] entries).
    pub fn initial_states(&self, k: &Kinematics, z: &mut [f64]) {
        match self {
            AttitudeLaw::Px4(_) => z.copy_from_slice(&Px4Attitude::initial(k)),
            _ => z.fill(0.0),
        }
    }

    /// The time within which the law claims the attitude error settles (s).
    pub fn settling_bound(&self) -> f64 {
        match self {
            AttitudeLaw::Ptsmc(c) => c.settling_bound(),
            AttitudeLaw::Ftsmc(c) => c.settling_bound(),
            AttitudeLaw::Se3(c) => c.settling_bound(),
            AttitudeLaw::Skyform(c) => c.settling_bound(),
            AttitudeLaw::Px4(c) => c.settling_bound(),
        }
    }

    /// Number of the law's own states ([`LawState`]).
    pub fn states(&self) -> usize {
        match self {
            AttitudeLaw::Px4(_) => px4::attitude::STATES,
            _ => 0,
        }
    }
}
