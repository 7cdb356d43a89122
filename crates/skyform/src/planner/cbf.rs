//! Baseline from the literature (not the paper's, not ours): the decentralised
//! control-barrier-function safety filter of Wang, Ames & Egerstedt, "Safety barrier
//! certificates for collisions-free multirobot systems", IEEE T-RO 33(3), 2017, for
//! double integrators (their §III–IV), applied to the planned state ξ̈ᵈ = Γ (eq 15).
//!
//! For agents i, j with Δp = ξ_i − ξ_j, Δv = ξ̇_i − ξ̇_j, safety distance D_s and equal
//! acceleration bounds a_max (their α_i = α_j):
//!
//! - C1 (barrier): h_ij = √(4 a_max (‖Δp‖ − D_s)) + Δpᵀ Δv / ‖Δp‖;
//! - C2 (certificate ḣ ≥ −γ h³, split half and half between i and j):
//!   −Δpᵀ Γ_i ≤ ½ b_ij, b_ij = γ h_ij³ ‖Δp‖ − (Δvᵀ Δp)²/‖Δp‖² + ‖Δv‖²
//!   + 2 a_max Δpᵀ Δv / √(4 a_max (‖Δp‖ − D_s));
//! - C3 (filter): Γ_i = argmin ‖Γ − Γ_i⁰‖² subject to C2 for every neighbour within R_ς,
//!   with Γ_i⁰ the planner's Γ without inter-agent terms (attraction and obstacles).
//!
//! The QP is solved by Hildreth's dual coordinate ascent (a fixed number of sweeps in
//! neighbour order, deterministic). skyform does not add their box |Γ| ≤ a_max (a_max
//! enters h only), nor a perturbation for symmetric deadlocks: the filter as published.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Parameters of the CBF filter (`[planner.cbf]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CbfParams {
    /// Acceleration bound a_max in the barrier (m/s²). Default 5.
    pub a_max: f64,
    /// Class-K gain γ of ḣ ≥ −γ h³. Default 1.
    pub gamma: f64,
    /// Safety distance D_s between planned positions (m). Default 1 (the paper's vehicle
    /// touches another at 0.674 m).
    pub safety_distance: f64,
}

impl Default for CbfParams {
    fn default() -> Self {
        Self {
            a_max: 5.0,
            gamma: 1.0,
            safety_distance: 1.0,
        }
    }
}

/// Sweeps of Hildreth's method.
const SWEEPS: usize = 50;

/// One half-space aᵀ Γ ≤ b (C2).
#[derive(Debug, Clone, Copy)]
pub struct Constraint {
    a: Vec3,
    b: f64,
}

impl CbfParams {
    /// C1–C2 for agent i at (`p`, `v`) against neighbour (`q`, `w`).
    pub fn constraint(&self, p: &Vec3, v: &Vec3, q: &Vec3, w: &Vec3) -> Constraint {
        let dp = p - q;
        let dv = v - w;
        let d = dp.norm().max(1e-9);
        let gap = (d - self.safety_distance).max(1e-9);
        let root = (4.0 * self.a_max * gap).sqrt();
        let rate = dp.dot(&dv) / d;
        let h = root + rate;
        let b = self.gamma * h.powi(3) * d - rate * rate
            + dv.norm_squared()
            + 2.0 * self.a_max * dp.dot(&dv) / root;
        Constraint { a: -dp, b: 0.5 * b }
    }
}

/// C3: the Γ closest to `nominal` that satisfies every constraint (Hildreth).
pub fn filter(nominal: &Vec3, constraints: &[Constraint]) -> Vec3 {
    if constraints.iter().all(|c| c.a.dot(nominal) <= c.b) {
        return *nominal;
    }
    let mut lambda = vec![0.0; constraints.len()];
    let mut u = *nominal;
    for _ in 0..SWEEPS {
        for (k, c) in constraints.iter().enumerate() {
            let aa = c.a.norm_squared();
            if aa == 0.0 {
                continue;
            }
            // dual coordinate step: λ_k ← max(0, λ_k + (aᵀu − b)/‖a‖²)
            let next = (lambda[k] + (c.a.dot(&u) - c.b) / aa).max(0.0);
            u -= c.a * (next - lambda[k]);
            lambda[k] = next;
        }
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_leaves_a_safe_command_and_projects_an_unsafe_one() {
        let c = CbfParams::default();
        // closing at 4 m/s, 1.2 m apart (0.2 m outside D_s): accelerating on towards j
        // violates C2 (h = 2 − 4 < 0)
        let (p, q) = (Vec3::zeros(), Vec3::new(1.2, 0.0, 0.0));
        let k = c.constraint(
            &p,
            &Vec3::new(2.0, 0.0, 0.0),
            &q,
            &Vec3::new(-2.0, 0.0, 0.0),
        );
        let push_on = Vec3::new(5.0, 0.0, 0.0);
        let out = filter(&push_on, &[k]);
        assert!(k.a.dot(&push_on) > k.b, "nominal unsafe");
        assert!(
            (k.a.dot(&out) - k.b).abs() < 1e-9,
            "on the boundary: {out:?}"
        );
        // the projection moves along a only (Δp ∥ x): y, z untouched
        assert!(out.y == 0.0 && out.z == 0.0 && out.x < 5.0);
        // separating: anything mild is safe
        let far = Vec3::new(3.0, 0.0, 0.0);
        let apart = c.constraint(
            &p,
            &Vec3::new(-1.0, 0.0, 0.0),
            &far,
            &Vec3::new(1.0, 0.0, 0.0),
        );
        let mild = Vec3::new(0.5, 0.3, 0.0);
        assert_eq!(filter(&mild, &[apart]), mild);
    }

    #[test]
    fn two_constraints_are_both_met() {
        let c = CbfParams::default();
        let p = Vec3::zeros();
        let v = Vec3::new(1.0, 1.0, 0.0);
        let ks = [
            c.constraint(&p, &v, &Vec3::new(2.0, 0.0, 0.0), &Vec3::zeros()),
            c.constraint(&p, &v, &Vec3::new(0.0, 2.0, 0.0), &Vec3::zeros()),
        ];
        let out = filter(&Vec3::new(4.0, 4.0, 0.0), &ks);
        for k in ks {
            assert!(k.a.dot(&out) <= k.b + 1e-6, "{out:?}");
        }
    }
}
