//! Beyond the paper (docs/flight.md "skyform design"): a reference governor that
//! starts the plan at the vehicle's own state (`[controller.governor]`, docs/model.md §10.11).
//!
//! Without a planner the tracked reference is ξ_g(t) = ξ_r(t) + δ(t), where the offset δ is
//! Mueller, Hehn & D'Andrea's (2015) minimum-jerk polynomial from
//! δ(0) = P(0) − ξ_r(0), δ̇(0) = Ṗ(0) − ξ̇_r(0), δ̈(0) = −ξ̈_r(0) (the vehicle starts
//! unaccelerated) to δ = δ̇ = δ̈ = 0 at t = T_g, and δ = 0 after: ξ_g starts exactly at the
//! vehicle and is ξ_r from T_g on, so the controller never sees the initial error as a
//! step. With a planner the plan itself starts at the vehicle's position and velocity.

use crate::math::Vec3;
use crate::plant::Kinematics;
use crate::reference::RefPoint;
use serde::{Deserialize, Serialize};

/// The governor's settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Governor {
    /// Time T_g (s) at which the governed reference joins ξ_r.
    pub time: f64,
}

impl Governor {
    /// The governed reference at `t` for a vehicle that started at `initial` while its
    /// reference started at `r0`; `r` is ξ_r(t).
    ///
    /// ```
    /// use skyform::control::governor::Governor;
    /// use skyform::math::Vec3;
    /// use skyform::plant::Kinematics;
    /// use skyform::reference::RefPoint;
    /// let g = Governor { time: 4.0 };
    /// let r = RefPoint { p: Vec3::new(1.0, 0.0, 0.0), v: Vec3::zeros(), a: Vec3::zeros() };
    /// let k = Kinematics::at_rest(Vec3::zeros());
    /// assert_eq!(g.shape(0.0, &k, &r, &r).p, Vec3::zeros()); // starts at the vehicle
    /// assert_eq!(g.shape(4.0, &k, &r, &r), r); // and joins ξ_r at T_g
    /// ```
    pub fn shape(&self, t: f64, initial: &Kinematics, r0: &RefPoint, r: &RefPoint) -> RefPoint {
        let tg = self.time;
        if t >= tg {
            return *r;
        }
        // docs/model.md §10.11 per axis, from (δ0, v0, a0) to rest at 0 in T_g
        let d0 = initial.position - r0.p;
        let v0 = initial.velocity - r0.v;
        let a0 = -r0.a;
        let dp = -d0 - v0 * tg - a0 * (0.5 * tg * tg);
        let dv = -v0 - a0 * tg;
        let da = -a0;
        let t5 = tg.powi(5);
        let alpha = (dp * 720.0 - dv * (360.0 * tg) + da * (60.0 * tg * tg)) / t5;
        let beta = (-dp * (360.0 * tg) + dv * (168.0 * tg * tg) - da * (24.0 * tg.powi(3))) / t5;
        let gamma =
            (dp * (60.0 * tg * tg) - dv * (24.0 * tg.powi(3)) + da * (3.0 * tg.powi(4))) / t5;
        let (t2, t3) = (t * t, t * t * t);
        let p = alpha * (t2 * t3 / 120.0)
            + beta * (t2 * t2 / 24.0)
            + gamma * (t3 / 6.0)
            + a0 * (t2 / 2.0)
            + v0 * t
            + d0;
        let v = alpha * (t2 * t2 / 24.0) + beta * (t3 / 6.0) + gamma * (t2 / 2.0) + a0 * t + v0;
        let a: Vec3 = alpha * (t3 / 6.0) + beta * (t2 / 2.0) + gamma * t + a0;
        RefPoint {
            p: r.p + p,
            v: r.v + v,
            a: r.a + a,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_meets_its_boundary_conditions() {
        let g = Governor { time: 3.0 };
        let r0 = RefPoint {
            p: Vec3::new(1.0, -2.0, 0.5),
            v: Vec3::new(0.0, 0.5, 0.5),
            a: Vec3::new(-0.25, 0.0, 0.0),
        };
        let k = Kinematics {
            velocity: Vec3::new(0.3, 0.0, -0.2),
            ..Kinematics::at_rest(Vec3::new(-4.0, 3.0, 2.0))
        };
        let s0 = g.shape(0.0, &k, &r0, &r0);
        assert!((s0.p - k.position).norm() < 1e-12);
        assert!((s0.v - k.velocity).norm() < 1e-12);
        assert!(s0.a.norm() < 1e-12, "starts unaccelerated: {:?}", s0.a);
        // just before T_g the offset, its rate and acceleration are ≈ 0 (ξ_r held at r0)
        let s1 = g.shape(3.0 - 1e-7, &k, &r0, &r0);
        assert!((s1.p - r0.p).norm() < 1e-9);
        assert!((s1.v - r0.v).norm() < 1e-6);
        assert!((s1.a - r0.a).norm() < 1e-4);
        // the offset's derivatives are consistent (finite differences; ξ_r is held at r0
        // here, so only δ moves)
        let h = 1e-5;
        let (a, b) = (
            g.shape(1.3 - h, &k, &r0, &r0),
            g.shape(1.3 + h, &k, &r0, &r0),
        );
        let m = g.shape(1.3, &k, &r0, &r0);
        assert!(((b.p - a.p) / (2.0 * h) - (m.v - r0.v)).norm() < 1e-6);
        assert!(((b.v - a.v) / (2.0 * h) - (m.a - r0.a)).norm() < 1e-6);
    }
}
