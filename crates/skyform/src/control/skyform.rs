//! Beyond the paper (docs/flight.md "skyform design", docs/model.md §10.8–§10.9): skyform's
//! predefined-time design for real airframes, `controller.position.kind = "skyform"` and
//! `controller.attitude.kind = "skyform"`. Ours, not the paper's.
//!
//! It keeps the paper's PTSMC structure — surface S = Ė + Ψ₁(E) (eq 28), control
//! U = ξ̈_d + K∘Ṗ + G − Ψ̇₁ − Ψ₂(S) − F̂ − ε sat(S/φ) (eq 30), the same on the attitude
//! (eq 46–53) — and changes what a real vehicle needs:
//! - a *practical* manifold: below a radius r the power terms' gain is frozen at its value
//!   at r (Ψ linear in E there), which bounds the loop gain near E = 0 and so removes the
//!   limit cycle that the unbounded gain ∝ ‖E‖^(−η) makes with any inner-loop lag;
//! - a tilt- and thrust-limited U (docs/model.md §10.8) inside the rotors' thrust range;
//! - the attitude loop on SO(3) in body rates with the airframe's J (e_R, ω as in
//!   docs/model.md §10.9, the PTSMC surface s = ω + Ψ₃(e_R)), so the body torque is
//!   J ω̇_d + ω × Jω and the command filter is not used.
//!
//! The reference governor ([`super::governor`]) and prioritised allocation
//! ([`crate::plant::allocation`]) are its other ingredients, set in the scenario.

use super::se3::Geometric;
use super::{PositionControl, PredefinedTime, Surface};
use crate::math::{norm, switch3, Vec3};
use crate::plant::{Kinematics, NominalModel};
use crate::reference::RefPoint;
use nalgebra::Matrix3;
use serde::{Deserialize, Serialize};

/// A predefined-time manifold Ψ (eq 25) made linear inside the ball ‖E‖ < r: there
/// Ψ(E) = λ E with λ = Ψ(r)/r, the slope at the radius, so Ψ is continuous, its gain never
/// exceeds λ, and outside the ball it is the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Practical {
    /// The paper's manifold.
    pub m: PredefinedTime,
    /// Radius r of the linear zone (0 = the paper's manifold).
    pub radius: f64,
}

impl Practical {
    /// The gain λ = ‖Ψ(r e₁)‖/r inside the linear zone (∞ for r = 0).
    pub fn slope(&self) -> f64 {
        if self.radius <= 0.0 {
            return f64::INFINITY;
        }
        self.m.psi(&Vec3::new(self.radius, 0.0, 0.0)).x / self.radius
    }

    /// Ψ(E).
    pub fn psi(&self, e: &Vec3) -> Vec3 {
        if norm(e) >= self.radius {
            self.m.psi(e)
        } else {
            e * self.slope()
        }
    }

    /// Ψ̇(E, Ė).
    pub fn psi_dot(&self, e: &Vec3, e_dot: &Vec3) -> Vec3 {
        if norm(e) >= self.radius {
            self.m.psi_dot(e, e_dot)
        } else {
            e_dot * self.slope()
        }
    }
}

/// Position law of the skyform design (`controller.position.kind = "skyform"`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkyformPosition {
    /// T_c1 (s) of the manifold Ψ₁ (eq 25). \[choice\] 3.
    pub tc1: f64,
    /// T_c2 (s) of the reaching law Ψ₂ (eq 30). \[choice\] 3.
    pub tc2: f64,
    /// α₁. Paper: 2.
    pub alpha1: f64,
    /// β₁. Paper: 2.
    pub beta1: f64,
    /// α₂. Paper: 1.
    pub alpha2: f64,
    /// β₂. Paper: 2.
    pub beta2: f64,
    /// η₁ ∈ (0, 1). Paper: 0.35.
    pub eta1: f64,
    /// η₂ ∈ (0, 1). Paper: 0.35.
    pub eta2: f64,
    /// Radius of Ψ₁'s linear zone (m); 0 = the paper's manifold. \[choice\] 0.05.
    pub linear_e: f64,
    /// Radius of Ψ₂'s linear zone (m/s); 0 = the paper's reaching law. \[choice\] 0.1.
    pub linear_s: f64,
    /// Switching gain ε (m/s²) of −ε sat(S/φ). \[choice\] 0.5.
    pub epsilon: f64,
    /// Boundary layer φ (m/s). \[choice\] 0.2.
    pub boundary_layer: f64,
    /// Largest tilt of the thrust direction (deg), docs/model.md §10.8. \[choice\] 35.
    pub max_tilt_deg: f64,
    /// Share η of the rotors' total thrust the position loop may use (the rest keeps
    /// attitude authority), docs/model.md §10.8. \[choice\] 0.85.
    pub thrust_share: f64,
    /// Smallest vertical thrust acceleration f_min (m/s²). \[choice\] 1.
    pub min_accel: f64,
    /// Apply the tilt and thrust limit (an ingredient that can be switched off to
    /// measure it). \[choice\] true.
    pub limit: bool,
}

impl Default for SkyformPosition {
    fn default() -> Self {
        Self {
            tc1: 3.0,
            tc2: 3.0,
            alpha1: 2.0,
            beta1: 2.0,
            alpha2: 1.0,
            beta2: 2.0,
            eta1: 0.35,
            eta2: 0.35,
            linear_e: 0.05,
            linear_s: 0.1,
            epsilon: 0.5,
            boundary_layer: 0.2,
            max_tilt_deg: 35.0,
            thrust_share: 0.85,
            min_accel: 1.0,
            limit: true,
        }
    }
}

/// The reaching law k′(α V^{−η/2} + c β V^{η/2}) S (eq 30: c = 2^{η/2}; eq 53: c = 1) as
/// a manifold with k′ = π/(2 η T_c √(αβ)), linear inside `radius`.
fn reaching(tc: f64, alpha: f64, beta: f64, eta: f64, c: f64, radius: f64) -> Practical {
    Practical {
        m: PredefinedTime {
            k: super::ptsmc::predefined_gain(tc, alpha, beta, eta),
            alpha,
            beta: c * beta,
            eta,
            eps: super::ptsmc::EPS_SING,
        },
        radius,
    }
}

impl SkyformPosition {
    /// Ψ₁ (eq 25, linear inside `linear_e`).
    pub fn manifold(&self) -> Practical {
        Practical {
            m: PredefinedTime::new(
                self.tc1,
                self.alpha1,
                self.beta1,
                self.eta1,
                super::ptsmc::EPS_SING,
            ),
            radius: self.linear_e,
        }
    }

    /// Ψ₂ (eq 30's reaching term, linear inside `linear_s`).
    pub fn reaching(&self) -> Practical {
        let c = 2f64.powf(self.eta2 / 2.0);
        reaching(
            self.tc2,
            self.alpha2,
            self.beta2,
            self.eta2,
            c,
            self.linear_s,
        )
    }

    /// The tilt- and thrust-limited thrust acceleration (docs/model.md §10.8, vertical first):
    /// f_z = clamp(u_z, f_min, f_max), h_max = min(f_z tan θ_max, √(f_max² − f_z²)),
    /// u_xy scaled to ‖u_xy‖ ≤ h_max keeping its direction.
    pub fn limited(&self, model: &NominalModel, u: &Vec3) -> Vec3 {
        let f_max = self.thrust_share * model.thrust_range.1 / model.mass;
        let f_min = self.min_accel.max(model.thrust_range.0 / model.mass);
        let fz = u.z.clamp(f_min, f_max.max(f_min));
        let h_max = (fz * self.max_tilt_deg.to_radians().tan())
            .min((f_max * f_max - fz * fz).max(0.0).sqrt());
        let h = u.x.hypot(u.y);
        let k = if h > h_max { h_max / h } else { 1.0 };
        Vec3::new(u.x * k, u.y * k, fz)
    }
}

impl SkyformPosition {
    /// U_c before the tilt and thrust limit: eq 30 with the practical Ψ₁, Ψ₂ and a
    /// boundary-layer switching term.
    pub fn unlimited(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
    ) -> Vec3 {
        d.a + model.drag_per_mass.component_mul(&k.velocity) + model.gravity_vector()
            - self.manifold().psi_dot(&s.e, &s.e_dot)
            - self.reaching().psi(&s.s)
            - f_hat
            - switch3(&s.s, Some(self.boundary_layer)) * self.epsilon
    }
}

impl PositionControl for SkyformPosition {
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface {
        let e = k.position - d.p; // eq 24
        let e_dot = k.velocity - d.v;
        let s = e_dot + self.manifold().psi(&e); // eq 28, practical Ψ₁
        Surface { e, e_dot, s }
    }

    fn control(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
    ) -> Vec3 {
        let u = self.unlimited(model, s, k, d, f_hat);
        if self.limit {
            self.limited(model, &u)
        } else {
            u
        }
    }

    fn settling_bound(&self) -> f64 {
        self.tc1 + self.tc2
    }
}

/// Attitude law of the skyform design (`controller.attitude.kind = "skyform"`): the PTSMC
/// of eq 46–53 on SO(3) in body rates.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkyformAttitude {
    /// T_c3 (s). \[choice\] 1.6 (paper: 1).
    pub tc3: f64,
    /// T_c4 (s). Paper: 0.5.
    pub tc4: f64,
    /// α₃. Paper: 50.
    pub alpha3: f64,
    /// β₃. Paper: 150.
    pub beta3: f64,
    /// α₄. Paper: 100.
    pub alpha4: f64,
    /// β₄. Paper: 200.
    pub beta4: f64,
    /// η₃ ∈ (0, 1). Paper: 0.25.
    pub eta3: f64,
    /// η₄ ∈ (0, 1). Paper: 0.15.
    pub eta4: f64,
    /// Radius of Ψ₃'s linear zone (rad). \[choice\] 0.05.
    pub linear_e: f64,
    /// Radius of Ψ₄'s linear zone (rad/s). \[choice\] 0.5.
    pub linear_s: f64,
}

impl Default for SkyformAttitude {
    fn default() -> Self {
        Self {
            tc3: 1.6,
            tc4: 0.5,
            alpha3: 50.0,
            beta3: 150.0,
            alpha4: 100.0,
            beta4: 200.0,
            eta3: 0.25,
            eta4: 0.15,
            linear_e: 0.05,
            linear_s: 0.5,
        }
    }
}

/// What the skyform attitude law commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyformCommand {
    /// Collective thrust u1 = m U·(R e3) (N).
    pub thrust: f64,
    /// Euler-angle acceleration whose body torque is J ω̇_d + ω × Jω.
    pub tau: Vec3,
    /// Attitude error e_R.
    pub e_r: Vec3,
}

impl SkyformAttitude {
    /// Ψ₃ on e_R (eq 47, linear inside `linear_e`).
    pub fn manifold(&self) -> Practical {
        Practical {
            m: PredefinedTime::new(
                self.tc3,
                self.alpha3,
                self.beta3,
                self.eta3,
                super::ptsmc::EPS_SING,
            ),
            radius: self.linear_e,
        }
    }

    /// Ψ₄ (eq 53's reaching term, linear inside `linear_s`).
    pub fn reaching(&self) -> Practical {
        reaching(
            self.tc4,
            self.alpha4,
            self.beta4,
            self.eta4,
            1.0,
            self.linear_s,
        )
    }

    /// The command for thrust acceleration `u`, yaw ψ_d and mass m: e_R, ω as in
    /// docs/model.md §10.9 (ω_d = 0 as RotorPy), ė_R = C(R, R_d) ω with
    /// C = ½(tr(RᵀR_d) I − RᵀR_d) (Lee et al. 2010), s = ω + Ψ₃(e_R),
    /// ω̇_d = −Ψ̇₃(e_R, ė_R) − Ψ₄(s). `None` if R_d is undefined or at 90° pitch.
    pub fn command(
        &self,
        k: &Kinematics,
        u: &Vec3,
        yaw_d: f64,
        mass: f64,
    ) -> Option<SkyformCommand> {
        let g = Geometric::new(k, u, yaw_d, mass)?;
        let rtrd = g.r.transpose() * g.r_d;
        let c = (Matrix3::identity() * rtrd.trace() - rtrd) * 0.5;
        let e_r_dot = c * g.omega;
        let m3 = self.manifold();
        let s = g.omega + m3.psi(&g.e_r);
        let wdot_d = -m3.psi_dot(&g.e_r, &e_r_dot) - self.reaching().psi(&s);
        Some(SkyformCommand {
            thrust: g.thrust,
            tau: Geometric::euler_acceleration(k, &wdot_d)?,
            e_r: g.e_r,
        })
    }
}

impl SkyformAttitude {
    /// T_c3 + T_c4.
    pub fn settling_bound(&self) -> f64 {
        self.tc3 + self.tc4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::VehicleParams;

    #[test]
    fn practical_manifold_is_continuous_and_its_gain_bounded() {
        let p = SkyformPosition::default().manifold();
        let r = p.radius;
        let inside = p.psi(&Vec3::new(r * (1.0 - 1e-12), 0.0, 0.0));
        let outside = p.psi(&Vec3::new(r, 0.0, 0.0));
        assert!((inside - outside).norm() < 1e-9, "{inside:?} {outside:?}");
        // the paper's gain grows without bound as E → 0; the practical one stops at λ
        let tiny = Vec3::new(1e-6, 0.0, 0.0);
        assert!((p.psi(&tiny).x / 1e-6 - p.slope()).abs() < 1e-9);
        assert!(p.m.psi(&tiny).x / 1e-6 > 10.0 * p.slope());
        assert!(p.psi_dot(&tiny, &Vec3::x()).x == p.slope());
    }

    #[test]
    fn limited_command_respects_tilt_and_thrust() {
        let mut v = crate::plant::Preset::Px4Quadx.params();
        v.model = crate::plant::PlantModel::RotorSpeed;
        let model = v.nominal();
        let c = SkyformPosition::default();
        let f_max = 0.85 * 20.0; // 0.85 · 4 T_max / m, T_max = 5 N, m = 1 kg
        for u in [
            Vec3::new(30.0, -10.0, 9.81),
            Vec3::new(0.0, 0.0, 40.0),
            Vec3::new(3.0, 4.0, -5.0),
            Vec3::new(1.0, 0.5, 9.81),
        ] {
            let l = c.limited(&model, &u);
            assert!(l.norm() <= f_max + 1e-9, "{u:?} → {l:?}");
            assert!(l.z >= 1.0 - 1e-12);
            let tilt = l.x.hypot(l.y).atan2(l.z).to_degrees();
            assert!(tilt <= 35.0 + 1e-9, "{u:?} → tilt {tilt}");
            // the horizontal direction is kept
            assert!((l.x * u.y - l.y * u.x).abs() < 1e-9);
        }
        let small = Vec3::new(1.0, 0.5, 9.81);
        assert_eq!(c.limited(&model, &small), small);
        let paper = VehicleParams::default().nominal();
        let big = Vec3::new(0.0, 0.0, 400.0);
        assert_eq!(c.limited(&paper, &big), big);
    }

    #[test]
    fn hover_needs_no_torque() {
        let a = SkyformAttitude::default();
        let k = Kinematics::at_rest(Vec3::zeros());
        let c = a.command(&k, &Vec3::new(0.0, 0.0, 9.81), 0.0, 2.0).unwrap();
        assert!((c.thrust - 19.62).abs() < 1e-12 && c.tau.norm() < 1e-15);
        // thrust toward +y needs a roll to −φ: τx < 0 (docs/model.md §1.1)
        let c = a.command(&k, &Vec3::new(0.0, 1.0, 9.81), 0.0, 1.0).unwrap();
        assert!(c.tau.x < 0.0, "{:?}", c.tau);
    }
}
