//! The second-order command filter that supplies A_d, Ȧ_d and Ä_d to the attitude loop
//! (docs/model.md): ẍ_f = ω_f²(A_d − x_f) − 2ω_f ẋ_f, critically damped.

use crate::math::{Real, Vec3, V3};
use serde::{Deserialize, Serialize};

/// Where the filter starts at t = 0. \[choice\]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FilterStart {
    /// At rest at the vehicle's attitude A(0) (skyform's default).
    #[default]
    Attitude,
    /// At rest at the first command A_d(0) (x_f(0) = A_d(0)).
    Command,
}

/// Critically damped second-order filter with bandwidth ω_f.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommandFilter {
    /// Bandwidth ω_f (rad/s). \[choice\] 40.
    pub omega: f64,
    /// Initial filter state x_f(0) (ẋ_f(0) = 0 either way).
    pub start: FilterStart,
}

impl Default for CommandFilter {
    fn default() -> Self {
        Self {
            omega: 40.0,
            start: FilterStart::Attitude,
        }
    }
}

impl CommandFilter {
    /// ẍ_f for input `input`, filter position `x` and rate `v`.
    #[inline]
    pub fn accel(&self, input: &Vec3, x: &Vec3, v: &Vec3) -> Vec3 {
        accel(self.omega, &(*input).into(), &(*x).into(), &(*v).into()).into()
    }
}

/// ẍ_f = ω_f²(input − x) − 2ω_f v, for one agent or a block.
#[inline(always)]
pub fn accel<R: Real>(omega: f64, input: &V3<R>, x: &V3<R>, v: &V3<R>) -> V3<R> {
    input
        .minus(x)
        .scale1(omega * omega)
        .minus(&v.scale1(2.0 * omega))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_settles_without_overshoot() {
        let f = CommandFilter::default();
        let (mut x, mut v) = (Vec3::zeros(), Vec3::zeros());
        let target = Vec3::new(1.0, -0.5, 0.0);
        let dt = 1e-4;
        let mut max_x = 0.0f64;
        for _ in 0..5000 {
            let a = f.accel(&target, &x, &v);
            v += a * dt;
            x += v * dt;
            max_x = max_x.max(x.x);
        }
        assert!((x - target).norm() < 1e-3);
        assert!(max_x <= 1.0 + 1e-3);
    }
}
