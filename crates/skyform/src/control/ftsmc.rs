//! Fixed-time sliding-mode control baseline (docs/model.md §8; the paper's ref. [22]).
//!
//! Per axis: s = ė + k₁ sig(e)^a + k₂ sig(e)^b with the reaching law
//! ṡ = −k₃ sig(s)^p − k₄ sig(s)^q. Polyakov's bound for ẋ = −c₁ sig(x)^p − c₂ sig(x)^q
//! (p < 1 < q) is 1/(c₁(1−p)) + 1/(c₂(q−1)); the law's settling bound is that of the
//! sliding phase plus that of the reaching phase.

use super::{AttitudeControl, AttitudeTarget, PositionControl, Surface};
use crate::math::{sig, Vec3};
use crate::plant::{Kinematics, NominalModel};
use crate::reference::RefPoint;
use serde::{Deserialize, Serialize};

/// Gains of one fixed-time sliding-mode law (the logic shared by both loops).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtsmcGains {
    /// k₁ (sliding surface, low power).
    pub k1: f64,
    /// k₂ (sliding surface, high power).
    pub k2: f64,
    /// k₃ (reaching law, low power).
    pub k3: f64,
    /// k₄ (reaching law, high power).
    pub k4: f64,
    /// a ∈ (0, 1).
    pub a: f64,
    /// b > 1.
    pub b: f64,
    /// p ∈ (0, 1).
    pub p: f64,
    /// q > 1.
    pub q: f64,
    /// Singularity guard ε_sing: |e|^{a−1} is evaluated at max(|e|, ε_sing).
    pub eps_sing: f64,
    /// Optional per-axis saturation of (k₁a|e|^{a−1} + k₂b|e|^{b−1})ė.
    pub derivative_limit: Option<f64>,
}

/// Declares the scenario-facing parameter struct of one loop's FTSMC with its defaults.
macro_rules! ftsmc_params {
    ($(#[$doc:meta])* $name:ident, k1 = $k1:expr, k2 = $k2:expr, k3 = $k3:expr, k4 = $k4:expr) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $name {
            /// k₁ (sliding surface, low power).
            pub k1: f64,
            /// k₂ (sliding surface, high power).
            pub k2: f64,
            /// k₃ (reaching law, low power).
            pub k3: f64,
            /// k₄ (reaching law, high power).
            pub k4: f64,
            /// a ∈ (0, 1). Default 0.5.
            pub a: f64,
            /// b > 1. Default 1.5.
            pub b: f64,
            /// p ∈ (0, 1). Default 0.5.
            pub p: f64,
            /// q > 1. Default 1.5.
            pub q: f64,
            /// Singularity guard ε_sing. Default 1e-6.
            pub eps_sing: f64,
            /// Optional per-axis saturation of the singular term
            /// (k₁a|e|^{a−1} + k₂b|e|^{b−1})ė. Default: none (the law as written).
            pub derivative_limit: Option<f64>,
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    k1: $k1,
                    k2: $k2,
                    k3: $k3,
                    k4: $k4,
                    a: 0.5,
                    b: 1.5,
                    p: 0.5,
                    q: 1.5,
                    eps_sing: super::ptsmc::EPS_SING,
                    derivative_limit: None,
                }
            }
        }

        impl $name {
            /// The gains as used by the law.
            pub fn gains(&self) -> FtsmcGains {
                FtsmcGains {
                    k1: self.k1,
                    k2: self.k2,
                    k3: self.k3,
                    k4: self.k4,
                    a: self.a,
                    b: self.b,
                    p: self.p,
                    q: self.q,
                    eps_sing: self.eps_sing,
                    derivative_limit: self.derivative_limit,
                }
            }
        }
    };
}

ftsmc_params!(
    /// FTSMC for the position loop. Defaults (docs/model.md §8): k₁ = k₂ = 1, k₃ = k₄ = 2,
    /// a = p = 0.5, b = q = 1.5.
    FtsmcPosition, k1 = 1.0, k2 = 1.0, k3 = 2.0, k4 = 2.0
);

ftsmc_params!(
    /// FTSMC for the attitude loop. Defaults (docs/model.md §8): k₁ = k₂ = 5, k₃ = k₄ = 20,
    /// a = p = 0.5, b = q = 1.5.
    FtsmcAttitude, k1 = 5.0, k2 = 5.0, k3 = 20.0, k4 = 20.0
);

impl FtsmcGains {
    /// Polyakov's bound of the sliding phase plus that of the reaching phase (s).
    pub fn settling_bound(&self) -> f64 {
        let phase =
            |c1: f64, c2: f64, lo: f64, hi: f64| 1.0 / (c1 * (1.0 - lo)) + 1.0 / (c2 * (hi - 1.0));
        phase(self.k1, self.k2, self.a, self.b) + phase(self.k3, self.k4, self.p, self.q)
    }

    fn surface(&self, e: Vec3, e_dot: Vec3) -> Surface {
        let s = e_dot + e.map(|x| self.k1 * sig(x, self.a) + self.k2 * sig(x, self.b));
        Surface { e, e_dot, s }
    }

    /// The acceleration the law asks for beyond the known model terms:
    /// −(k₁a|e|^{a−1} + k₂b|e|^{b−1})ė − k₃ sig(s)^p − k₄ sig(s)^q.
    fn law(&self, s: &Surface) -> Vec3 {
        Vec3::from_fn(|i, _| {
            let e = s.e[i].abs().max(self.eps_sing);
            let mut d = (self.k1 * self.a * e.powf(self.a - 1.0)
                + self.k2 * self.b * e.powf(self.b - 1.0))
                * s.e_dot[i];
            if let Some(lim) = self.derivative_limit {
                d = d.clamp(-lim, lim);
            }
            -d - self.k3 * sig(s.s[i], self.p) - self.k4 * sig(s.s[i], self.q)
        })
    }
}

impl PositionControl for FtsmcPosition {
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface {
        self.gains().surface(k.position - d.p, k.velocity - d.v)
    }

    fn control(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
    ) -> Vec3 {
        model.gravity_vector() + model.drag_per_mass.component_mul(&k.velocity) + d.a - f_hat
            + self.gains().law(s)
    }

    fn settling_bound(&self) -> f64 {
        self.gains().settling_bound()
    }
}

impl AttitudeControl for FtsmcAttitude {
    fn surface(&self, k: &Kinematics, r: &AttitudeTarget) -> Surface {
        self.gains()
            .surface(k.attitude - r.a, k.attitude_rate - r.a_dot)
    }

    fn control(&self, s: &Surface, r: &AttitudeTarget) -> Vec3 {
        r.a_ddot + self.gains().law(s)
    }

    fn settling_bound(&self) -> f64 {
        self.gains().settling_bound()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polyakov_bounds_of_the_defaults() {
        // sliding 1/(1·0.5) + 1/(1·0.5) = 4, reaching 1/(2·0.5) + 1/(2·0.5) = 2
        assert!((FtsmcPosition::default().settling_bound() - 6.0).abs() < 1e-12);
        // sliding 2/(5·0.5) = 0.8, reaching 2/(20·0.5) = 0.2
        assert!((FtsmcAttitude::default().settling_bound() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn finite_at_zero_error_with_rate() {
        let c = FtsmcPosition::default();
        let k = Kinematics {
            velocity: Vec3::new(0.0, 0.0, -0.5),
            ..Kinematics::at_rest(Vec3::zeros())
        };
        let d = RefPoint {
            p: Vec3::zeros(),
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        };
        let s = c.surface(&k, &d);
        let u = c.control(
            &crate::plant::VehicleParams::default().nominal(),
            &s,
            &k,
            &d,
            &Vec3::zeros(),
        );
        assert!(u.iter().all(|x| x.is_finite()));
        // The singular derivative term is large here: 1·0.5·(1e-6)^(-0.5)·0.5 = 250.
        assert!(u.z > 200.0, "{u:?}");
        let limited = FtsmcPosition {
            derivative_limit: Some(10.0),
            ..c
        };
        let u2 = limited.control(
            &crate::plant::VehicleParams::default().nominal(),
            &s,
            &k,
            &d,
            &Vec3::zeros(),
        );
        assert!(u2.z < 30.0, "{u2:?}");
    }

    #[test]
    fn zero_error_zero_command() {
        let c = FtsmcAttitude::default();
        let r = AttitudeTarget {
            a: Vec3::zeros(),
            a_dot: Vec3::zeros(),
            a_ddot: Vec3::zeros(),
        };
        let s = c.surface(&Kinematics::at_rest(Vec3::zeros()), &r);
        assert_eq!(c.control(&s, &r), Vec3::zeros());
    }
}
