//! Predefined-time sliding-mode control (eq 24–30 and 46–53; docs/model.md §4): the
//! gains, and the position and attitude laws written once for any [`Real`] from the terms
//! of [`super::predefined`].

pub use super::predefined::{predefined_gain, PredefinedTime, Reaching, Sliding, EPS_SING};
use super::{AttitudeControl, AttitudeTarget, PositionControl, Surface};
use crate::math::{Real, Vec3, V3};
use crate::plant::{Kinematics, NominalModel};
use crate::reference::RefPoint;
use serde::{Deserialize, Serialize};

/// The position law's constants (eq 25, 30), computed once per world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionPtsmcLaw {
    /// Ψ₁ (eq 25).
    pub manifold: PredefinedTime,
    /// The reaching term of eq 30.
    pub reaching: Reaching,
    /// ε_N.
    pub epsilon_n: f64,
    /// δ of `sat(S/δ)`, or exact `sign`.
    pub boundary_layer: Option<f64>,
}

impl PositionPtsmcLaw {
    /// U = −k′(…)S + ξ̈_d + K Ṗ + g e₃ − Ψ̇₁ − f̂ − ε_N sign(S) (eq 30, with the sign
    /// of the switching term corrected: docs/errata.md).
    #[inline(always)]
    pub fn control<R: Real>(
        &self,
        model: &NominalModel,
        s: &Sliding<R>,
        vel: &V3<R>,
        a_d: &V3<R>,
        f_hat: &V3<R>,
    ) -> V3<R> {
        let sw = match self.boundary_layer {
            None => s.s.map(R::sign),
            Some(d) => s.s.map(|x| x.sat(d)),
        };
        self.reaching
            .term(&s.s)
            .negate()
            .plus(a_d)
            .plus(&V3::splat(&model.drag_per_mass).cmul(vel))
            .plus(&V3::splat(&model.gravity_vector()))
            .minus(&self.manifold.psi_dot_of(s))
            .minus(f_hat)
            .minus(&sw.scale1(self.epsilon_n))
    }
}

/// The attitude law's constants (eq 47, 53).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudePtsmcLaw {
    /// Ψ_A (eq 47).
    pub manifold: PredefinedTime,
    /// The reaching term of eq 53.
    pub reaching: Reaching,
}

impl AttitudePtsmcLaw {
    /// τ = Ä_d − Ψ̇_A − k₄′(…)S_A (eq 53 with F_A = 0 for the paper model).
    #[inline(always)]
    pub fn control<R: Real>(&self, s: &Sliding<R>, a_ddot: &V3<R>) -> V3<R> {
        a_ddot
            .minus(&self.manifold.psi_dot_of(s))
            .minus(&self.reaching.term(&s.s))
    }
}

/// Position-loop PTSMC gains (paper §4.1 values by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PtsmcPosition {
    /// Predefined time of the error on the surface, T_c1 (s). Paper: 0.5.
    pub tc1: f64,
    /// Predefined time of the reaching phase, T_c2 (s). Paper: 5.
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
    /// Switching gain ε_N (m/s²) of −ε_N sign(S). \[choice\] 0.2.
    pub epsilon_n: f64,
    /// Boundary layer δ: `sat(S/δ)` replaces `sign(S)` when set. Default: exact sign.
    pub boundary_layer: Option<f64>,
    /// Singularity guard ε_sing (m). Default 1e-6.
    pub eps_sing: f64,
}

impl Default for PtsmcPosition {
    fn default() -> Self {
        Self {
            tc1: 0.5,
            tc2: 5.0,
            alpha1: 2.0,
            beta1: 2.0,
            alpha2: 1.0,
            beta2: 2.0,
            eta1: 0.35,
            eta2: 0.35,
            epsilon_n: 0.2,
            boundary_layer: None,
            eps_sing: EPS_SING,
        }
    }
}

impl PtsmcPosition {
    /// The manifold Ψ of eq 25.
    pub fn manifold(&self) -> PredefinedTime {
        PredefinedTime::new(self.tc1, self.alpha1, self.beta1, self.eta1, self.eps_sing)
    }

    /// k₂′ = π / (2 η₂ T_c2 √(α₂β₂)) (eq 30).
    pub fn k2_prime(&self) -> f64 {
        self.law().reaching.k
    }

    /// The law's constants.
    pub fn law(&self) -> PositionPtsmcLaw {
        let c = 2f64.powf(self.eta2 / 2.0);
        PositionPtsmcLaw {
            manifold: self.manifold(),
            reaching: Reaching::new(self.tc2, self.alpha2, self.beta2, self.eta2, c),
            epsilon_n: self.epsilon_n,
            boundary_layer: self.boundary_layer,
        }
    }
}

impl PositionControl for PtsmcPosition {
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface {
        let e = k.position - d.p; // eq 24
        let e_dot = k.velocity - d.v;
        let s = e_dot + self.manifold().psi(&e); // eq 28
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
        let law = self.law();
        let sl = law
            .manifold
            .sliding_with(s.e.into(), s.e_dot.into(), s.s.into());
        law.control(
            model,
            &sl,
            &k.velocity.into(),
            &d.a.into(),
            &(*f_hat).into(),
        )
        .into()
    }

    fn settling_bound(&self) -> f64 {
        self.tc1 + self.tc2
    }
}

/// Attitude-loop PTSMC gains (paper §4.1 values by default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PtsmcAttitude {
    /// T_c3 (s). Paper: 1.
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
    /// Singularity guard ε_sing (rad). Default 1e-6.
    pub eps_sing: f64,
}

impl Default for PtsmcAttitude {
    fn default() -> Self {
        Self {
            tc3: 1.0,
            tc4: 0.5,
            alpha3: 50.0,
            beta3: 150.0,
            alpha4: 100.0,
            beta4: 200.0,
            eta3: 0.25,
            eta4: 0.15,
            eps_sing: EPS_SING,
        }
    }
}

impl PtsmcAttitude {
    /// The manifold Ψ_A (eq 47).
    pub fn manifold(&self) -> PredefinedTime {
        PredefinedTime::new(self.tc3, self.alpha3, self.beta3, self.eta3, self.eps_sing)
    }

    /// k₄′ = π / (2 η₄ T_c4 √(α₄β₄)) (eq 53).
    pub fn k4_prime(&self) -> f64 {
        self.law().reaching.k
    }

    /// The law's constants.
    pub fn law(&self) -> AttitudePtsmcLaw {
        AttitudePtsmcLaw {
            manifold: self.manifold(),
            reaching: Reaching::new(self.tc4, self.alpha4, self.beta4, self.eta4, 1.0),
        }
    }
}

impl AttitudeControl for PtsmcAttitude {
    fn surface(&self, k: &Kinematics, r: &AttitudeTarget) -> Surface {
        let e = k.attitude - r.a; // eq 46
        let e_dot = k.attitude_rate - r.a_dot;
        let s = e_dot + self.manifold().psi(&e);
        Surface { e, e_dot, s }
    }

    fn control(&self, s: &Surface, r: &AttitudeTarget) -> Vec3 {
        let law = self.law();
        let sl = law
            .manifold
            .sliding_with(s.e.into(), s.e_dot.into(), s.s.into());
        law.control(&sl, &r.a_ddot.into()).into()
    }

    fn settling_bound(&self) -> f64 {
        self.tc3 + self.tc4
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::norm;
    use crate::plant::VehicleParams;
    use proptest::prelude::*;
    use std::f64::consts::PI;

    /// Integrates Ė = −Ψ(E) with RK4 and a step proportional to ‖E‖/‖Ψ‖; returns the
    /// time at which ‖E‖ < 1e-6.
    fn time_to_converge(m: &PredefinedTime, e0: Vec3, horizon: f64) -> Option<f64> {
        let mut e = e0;
        let mut t = 0.0;
        while t < horizon {
            if norm(&e) < 1e-6 {
                return Some(t);
            }
            let rate = norm(&m.psi(&e));
            let h = (1e-3 * norm(&e) / rate).min(1e-4);
            let k1 = -m.psi(&e);
            let k2 = -m.psi(&(e + k1 * (h / 2.0)));
            let k3 = -m.psi(&(e + k2 * (h / 2.0)));
            let k4 = -m.psi(&(e + k3 * h));
            e += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            t += h;
        }
        None
    }

    fn direction() -> impl Strategy<Value = Vec3> {
        (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)
            .prop_filter("non-zero", |(a, b, c)| a * a + b * b + c * c > 1e-4)
            .prop_map(|(a, b, c)| Vec3::new(a, b, c).normalize())
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        #[test]
        fn position_manifold_converges_before_tc1(d in direction(), log_r in -3.0f64..3.0) {
            let c = PtsmcPosition::default();
            let t = time_to_converge(&c.manifold(), d * 10f64.powf(log_r), 2.0 * c.tc1);
            prop_assert!(t.is_some_and(|t| t < c.tc1), "t = {t:?}, bound {}", c.tc1);
        }

        #[test]
        fn attitude_manifold_converges_before_tc3(d in direction(), log_r in -3.0f64..3.0) {
            let c = PtsmcAttitude::default();
            let t = time_to_converge(&c.manifold(), d * 10f64.powf(log_r), 2.0 * c.tc3);
            prop_assert!(t.is_some_and(|t| t < c.tc3), "t = {t:?}, bound {}", c.tc3);
        }

        #[test]
        fn psi_dot_matches_finite_difference(e in (-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0),
                                             v in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0)) {
            let e = Vec3::new(e.0, e.1, e.2);
            prop_assume!(norm(&e) > 1e-2);
            let v = Vec3::new(v.0, v.1, v.2);
            let m = PtsmcPosition::default().manifold();
            let h = 1e-6;
            let fd = (m.psi(&(e + v * h)) - m.psi(&(e - v * h))) / (2.0 * h);
            let an = m.psi_dot(&e, &v);
            prop_assert!((fd - an).norm() <= 1e-6 * (1.0 + an.norm()), "fd {fd:?} an {an:?}");
        }
    }

    #[test]
    fn paper_gains() {
        let p = PtsmcPosition::default();
        assert!((p.manifold().k - PI / 0.7).abs() < 1e-12);
        assert!((p.k2_prime() - PI / (2.0 * 0.35 * 5.0 * 2f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn zero_error_gives_finite_exact_outputs() {
        let c = PtsmcPosition::default();
        let model = VehicleParams::default().nominal();
        let k = Kinematics::at_rest(Vec3::new(1.0, 2.0, 3.0));
        let d = RefPoint {
            p: k.position,
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        };
        let s = c.surface(&k, &d);
        assert_eq!(s.s, Vec3::zeros());
        let u = c.control(&model, &s, &k, &d, &Vec3::zeros());
        // At E = Ė = 0 only gravity is left to cancel.
        assert_eq!(u, Vec3::new(0.0, 0.0, 9.81));

        // E = 0 with Ė ≠ 0: Ψ̇ is evaluated at ε_sing, finite.
        let k2 = Kinematics {
            velocity: Vec3::new(0.0, 0.0, -0.5),
            ..k
        };
        let s2 = c.surface(&k2, &d);
        let u2 = c.control(&model, &s2, &k2, &d, &Vec3::zeros());
        assert!(u2.iter().all(|x| x.is_finite()), "{u2:?}");

        let a = PtsmcAttitude::default();
        let r = AttitudeTarget {
            a: Vec3::zeros(),
            a_dot: Vec3::zeros(),
            a_ddot: Vec3::zeros(),
        };
        let sa = a.surface(&Kinematics::at_rest(Vec3::zeros()), &r);
        assert_eq!(a.control(&sa, &r), Vec3::zeros());
        let ka = Kinematics {
            attitude_rate: Vec3::new(0.3, 0.0, 0.0),
            ..Kinematics::at_rest(Vec3::zeros())
        };
        let sa2 = a.surface(&ka, &r);
        assert!(a.control(&sa2, &r).iter().all(|x| x.is_finite()));
    }

    #[test]
    fn drag_is_compensated_with_a_plus_sign() {
        // eq 30 at S = 0 (E = 0, Ė = 0) and ξ̈_d = 0: U = K∘Ṗ + G, K = drag / m. With the
        // sign of the drag term flipped, U_x would be −0.0909 instead of +0.0909.
        let c = PtsmcPosition::default();
        let model = VehicleParams::default().nominal();
        let v = Vec3::new(1.0, -2.0, 0.5);
        let k = Kinematics {
            velocity: v,
            ..Kinematics::at_rest(Vec3::new(3.0, 1.0, 2.0))
        };
        let d = RefPoint {
            p: k.position,
            v,
            a: Vec3::zeros(),
        };
        let s = c.surface(&k, &d);
        assert_eq!(s.s, Vec3::zeros());
        let u = c.control(&model, &s, &k, &d, &Vec3::zeros());
        // the paper's vehicle: m = 1.1 kg, drag 0.1 N·s/m per axis
        let kd = 0.1 / 1.1;
        let want = Vec3::new(kd, -2.0 * kd, 9.81 + 0.5 * kd);
        assert!((u - want).norm() < 1e-12, "{u:?} vs {want:?}");
        // and the estimate F̂ enters with a minus sign
        let u_hat = c.control(&model, &s, &k, &d, &Vec3::new(0.0, 0.0, 1.5));
        assert!((u_hat.z - (want.z - 1.5)).abs() < 1e-12);
    }

    #[test]
    fn tiny_errors_do_not_overflow() {
        let m = PtsmcPosition::default().manifold();
        let p = m.psi(&Vec3::new(1e-300, 0.0, 0.0));
        assert!(p.x.is_finite() && p.x > 0.0 && p.x < 1e-100);
    }
}
