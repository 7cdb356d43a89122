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
    /// Time T_g (s) at which the governed reference joins ξ_r; with `accel`, the shortest.
    pub time: f64,
    /// (ours) The largest acceleration (m/s²) the offset δ may ask: T_g grows with the
    /// initial error until it does ([`Governor::duration`]). Default none: T_g = `time`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accel: Option<f64>,
}

/// Peak |δ̈|·T²/|δ₀| of the rest-to-rest minimum-jerk offset: δ̈ = δ₀(−60τ + 180τ² −
/// 120τ³)/T², τ = t/T, largest at τ = (3 − √3)/6, where it is 10/√3.
pub const PEAK_POSITION: f64 = 5.773_502_691_896_258;
/// Peak |δ̈|·T/|v₀| of the minimum-jerk offset from (0, v₀, 0) to rest: δ̈ = v₀(−36τ +
/// 96τ² − 60τ³)/T, largest in magnitude at τ = (16 − √76)/30.
pub const PEAK_VELOCITY: f64 = 3.940_233_952_969_700_6;

impl Governor {
    /// T_g for a vehicle starting at `initial` while its reference starts at `r0`:
    /// `time`, or with `accel` = a the larger of `time` and the T at which the triangle
    /// bound on the offset's acceleration, `PEAK_POSITION`·‖δ₀‖/T² + `PEAK_VELOCITY`·‖v₀‖/T,
    /// equals a (docs/model.md §10.11). The reference's own initial acceleration ξ̈_r(0),
    /// which δ also cancels, is not counted.
    pub fn duration(&self, initial: &Kinematics, r0: &RefPoint) -> f64 {
        let Some(a) = self.accel else {
            return self.time;
        };
        let d = (initial.position - r0.p).norm();
        let v = (initial.velocity - r0.v).norm();
        // x = 1/T solves PEAK_POSITION d x² + PEAK_VELOCITY v x − a = 0
        let (p, q) = (PEAK_POSITION * d, PEAK_VELOCITY * v);
        let t = if p > 0.0 {
            2.0 * p / (-q + (q * q + 4.0 * p * a).sqrt())
        } else {
            q / a
        };
        self.time.max(t)
    }

    /// The governed reference at `t` for a vehicle that started at `initial` while its
    /// reference started at `r0`; `r` is ξ_r(t).
    ///
    /// ```
    /// use skyform::control::governor::Governor;
    /// use skyform::math::Vec3;
    /// use skyform::plant::Kinematics;
    /// use skyform::reference::RefPoint;
    /// let g = Governor { time: 4.0, accel: None };
    /// let r = RefPoint { p: Vec3::new(1.0, 0.0, 0.0), v: Vec3::zeros(), a: Vec3::zeros() };
    /// let k = Kinematics::at_rest(Vec3::zeros());
    /// assert_eq!(g.shape(0.0, &k, &r, &r).p, Vec3::zeros()); // starts at the vehicle
    /// assert_eq!(g.shape(4.0, &k, &r, &r), r); // and joins ξ_r at T_g
    /// ```
    pub fn shape(&self, t: f64, initial: &Kinematics, r0: &RefPoint, r: &RefPoint) -> RefPoint {
        let tg = self.duration(initial, r0);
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

    /// The largest ‖δ̈‖ over [0, T_g) on a fine grid (ξ_r held at r0, so only δ moves).
    fn peak_accel(g: &Governor, k: &Kinematics, r0: &RefPoint) -> f64 {
        let tg = g.duration(k, r0);
        (0..20_000)
            .map(|i| (g.shape(tg * i as f64 / 20_000.0, k, r0, r0).a - r0.a).norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn the_time_follows_the_acceleration_limit() {
        let r0 = RefPoint {
            p: Vec3::zeros(),
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        };
        let g = Governor {
            time: 4.0,
            accel: Some(2.0),
        };
        // a 20 m start at rest: T = √(10/√3 · 20 / 2) = 7.598 s, the peak exactly 2 m/s²
        let far = Kinematics::at_rest(Vec3::new(12.0, -16.0, 0.0));
        let t = g.duration(&far, &r0);
        assert!(
            (t - (PEAK_POSITION * 20.0 / 2.0).sqrt()).abs() < 1e-12,
            "{t}"
        );
        assert!((t - 7.598).abs() < 1e-3, "{t}");
        let peak = peak_accel(&g, &far, &r0);
        assert!((peak - 2.0).abs() < 1e-4, "{peak}");
        // from (0, v0) alone: T = 3.9402 · v0 / a, the peak again the limit
        let moving = Kinematics {
            velocity: Vec3::new(0.0, 0.0, 3.0),
            ..Kinematics::at_rest(Vec3::zeros())
        };
        let g1 = Governor { time: 0.5, ..g };
        assert!((g1.duration(&moving, &r0) - PEAK_VELOCITY * 1.5).abs() < 1e-12);
        assert!((peak_accel(&g1, &moving, &r0) - 2.0).abs() < 1e-4);
        // both: the triangle bound keeps the peak at or below the limit
        let both = Kinematics {
            velocity: Vec3::new(-2.0, 1.0, 0.0),
            ..far
        };
        assert!(peak_accel(&g, &both, &r0) <= 2.0 + 1e-9);
        // a small start keeps the given time; no limit keeps it too
        let near = Kinematics::at_rest(Vec3::new(0.5, 0.0, 0.0));
        assert_eq!(g.duration(&near, &r0), 4.0);
        let fixed = Governor { accel: None, ..g };
        assert_eq!(fixed.duration(&far, &r0), 4.0);
    }

    #[test]
    fn offset_meets_its_boundary_conditions() {
        let g = Governor {
            time: 3.0,
            accel: None,
        };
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
