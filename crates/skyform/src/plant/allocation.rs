//! Rotor allocation (beyond the paper; docs/model.md §10.2, §10.3): the map between the four
//! rotor thrusts f and the collective thrust and body torque `[T, τx, τy, τz]`, for any
//! four rotors in the body x–y plane, all thrusting along +z_B.
//!
//! `[T, τ]ᵀ = A f` with `A = [[1,…,1], [y_i], [−x_i], [κ d_i]]`, κ = k_m/k_η, d_i = ±1 the
//! spin direction (+1: reaction torque along +z_B), exactly as RotorPy 3.0.0
//! (`vehicles/multirotor.py:168-173`, `controllers/quadrotor_control.py:67-74`).
//!
//! [`Mixer::allocate`] inverts A (RotorPy's `TM_to_f`, no saturation handling);
//! [`Mixer::allocate_prioritised`] keeps every rotor inside `[f_min, f_max]` and gives up
//! authority in a documented order: roll/pitch torque first kept (scaled only if it alone
//! does not fit), then the collective thrust (shifted), then yaw torque (clamped, given up
//! first) — Faessler, Falanga & Scaramuzza (2017), PX4's sequential desaturation.

use crate::math::{Real, Vec3, V3};
use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

/// How a rotor plant turns (T, τ) into rotor commands.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AllocationMode {
    /// f = A⁻¹[T, τ], then each rotor clipped on its own (RotorPy, SE3Control).
    #[default]
    Plain,
    /// [`Mixer::allocate_prioritised`]: roll/pitch kept, collective next, yaw given up first.
    Prioritised,
}

/// The mixer of one airframe: A and its inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mixer {
    a: Matrix4<f64>,
    inv: Matrix4<f64>,
}

/// The mixer's forward map A, rows [T, τx, τy, τz].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Forward(pub [[f64; 4]; 4]);

impl Forward {
    /// [T, τ]ᵀ = A f for one agent or a block: row i is ((A_i0 f_0 + A_i1 f_1) + A_i2 f_2)
    /// + A_i3 f_3, the order of nalgebra's matrix–vector product.
    #[inline(always)]
    pub fn mix_of<R: Real>(&self, f: &[R; 4]) -> (R, V3<R>) {
        let a = &self.0;
        let row = |i: usize| ((f[0] * a[i][0] + f[1] * a[i][1]) + f[2] * a[i][2]) + f[3] * a[i][3];
        (row(0), V3::new(row(1), row(2), row(3)))
    }
}

/// What [`Mixer::allocate_prioritised`] had to give up.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Allocation {
    /// Rotor thrusts (N), each within `[f_min, f_max]`.
    pub thrusts: [f64; 4],
    /// Factor applied to (τx, τy) (1 = kept).
    pub roll_pitch_scale: f64,
    /// Shift of the collective thrust per rotor (N; 0 = kept).
    pub collective_shift: f64,
    /// Yaw torque actually allocated (N·m).
    pub yaw: f64,
}

impl Mixer {
    /// The mixer of rotors at body positions `positions` (x, y; m) with spin directions
    /// `directions` (±1) and yaw-moment-to-thrust ratio κ (m). `None` if A is singular.
    ///
    /// ```
    /// use skyform::control::allocation::Mixer;
    /// use skyform::math::Vec3;
    /// let l = 0.17;
    /// let m = Mixer::new(&[[l, -l], [-l, l], [l, l], [-l, -l]], &[-1.0, -1.0, 1.0, 1.0], 0.02).unwrap();
    /// let f = m.allocate(9.81, &Vec3::new(0.1, -0.2, 0.01));
    /// let (t, tau) = m.mix(&f);
    /// assert!((t - 9.81).abs() < 1e-12 && (tau - Vec3::new(0.1, -0.2, 0.01)).norm() < 1e-12);
    /// ```
    pub fn new(positions: &[[f64; 2]; 4], directions: &[f64; 4], kappa: f64) -> Option<Self> {
        let mut a = Matrix4::zeros();
        for i in 0..4 {
            a[(0, i)] = 1.0;
            a[(1, i)] = positions[i][1];
            a[(2, i)] = -positions[i][0];
            a[(3, i)] = kappa * directions[i];
        }
        let inv = a.try_inverse()?;
        inv.iter().all(|v| v.is_finite()).then_some(Self { a, inv })
    }

    /// Collective thrust and body torque of rotor thrusts `f` (docs/model.md §2.5, §10.2).
    pub fn mix(&self, f: &[f64; 4]) -> (f64, Vec3) {
        let (t, tau) = self.forward().mix_of(f);
        (t, tau.into())
    }

    /// The forward map A alone (what the plant's derivative needs).
    pub fn forward(&self) -> Forward {
        Forward(std::array::from_fn(|i| {
            std::array::from_fn(|j| self.a[(i, j)])
        }))
    }

    /// f = A⁻¹ [T, τ]ᵀ (RotorPy's `TM_to_f`; no limits).
    pub fn allocate(&self, thrust: f64, tau: &Vec3) -> [f64; 4] {
        let f = self.inv * Vector4::new(thrust, tau.x, tau.y, tau.z);
        [f[0], f[1], f[2], f[3]]
    }

    fn column(&self, j: usize) -> [f64; 4] {
        let c = self.inv.column(j);
        [c[0], c[1], c[2], c[3]]
    }

    /// Rotor thrusts inside `[f_min, f_max]` for the wrench (T, τ), docs/model.md §10.3. A
    /// feasible wrench is allocated unchanged (A⁻¹); otherwise
    /// 1. f⁰ = a_T T + a_x τx + a_y τy; if its spread σ exceeds f_max − f_min, (τx, τy) is
    ///    scaled by (f_max − f_min)/σ;
    /// 2. the collective is shifted by δ = max(0, f_min − min f⁰) − max(0, max f⁰ − f_max)
    ///    (both ways, "airmode");
    /// 3. τz is clamped to the interval that keeps every rotor in bounds (it contains 0).
    ///
    /// Inside the feasible set nothing is given up and the result is [`Mixer::allocate`].
    pub fn allocate_prioritised(
        &self,
        thrust: f64,
        tau: &Vec3,
        f_min: f64,
        f_max: f64,
    ) -> Allocation {
        // 0. a feasible wrench is allocated as it is (round-off of A⁻¹ forgiven)
        let plain = self.allocate(thrust, tau);
        let eps = 1e-12 * f_max.abs().max(1.0);
        if plain
            .iter()
            .all(|f| (f_min - eps..=f_max + eps).contains(f))
        {
            return Allocation {
                thrusts: plain.map(|f| f.clamp(f_min, f_max)),
                roll_pitch_scale: 1.0,
                collective_shift: 0.0,
                yaw: tau.z,
            };
        }
        let (at, ax, ay, az) = (
            self.column(0),
            self.column(1),
            self.column(2),
            self.column(3),
        );
        let rp = |s: f64| -> [f64; 4] {
            std::array::from_fn(|i| at[i] * thrust + s * (ax[i] * tau.x + ay[i] * tau.y))
        };
        let spread = |f: &[f64; 4]| {
            let hi = f.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v));
            let lo = f.iter().fold(f64::INFINITY, |m, v| m.min(*v));
            (lo, hi)
        };
        let mut f = rp(1.0);
        let (lo, hi) = spread(&f);
        let range = f_max - f_min;
        let mut scale = 1.0;
        if hi - lo > range {
            scale = range / (hi - lo);
            f = rp(scale);
        }
        // step 2: shift the collective into bounds
        let (lo, hi) = spread(&f);
        let shift = (f_min - lo).max(0.0) - (hi - f_max).max(0.0);
        for v in &mut f {
            *v += shift;
        }
        // step 3: the yaw interval that keeps every rotor in bounds
        let (mut ylo, mut yhi) = (f64::NEG_INFINITY, f64::INFINITY);
        for i in 0..4 {
            if az[i] != 0.0 {
                let (a, b) = ((f_min - f[i]) / az[i], (f_max - f[i]) / az[i]);
                ylo = ylo.max(a.min(b));
                yhi = yhi.min(a.max(b));
            }
        }
        // rounding may leave a rotor a few ulp outside, which makes the interval miss 0
        let yaw = tau.z.clamp(ylo.min(0.0), yhi.max(0.0));
        let thrusts = std::array::from_fn(|i| (f[i] + az[i] * yaw).clamp(f_min, f_max));
        Allocation {
            thrusts,
            roll_pitch_scale: scale,
            collective_shift: shift,
            yaw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn px4() -> Mixer {
        let l = 0.17;
        Mixer::new(
            &[[l, -l], [-l, l], [l, l], [-l, -l]],
            &[-1.0, -1.0, 1.0, 1.0],
            0.02,
        )
        .unwrap()
    }

    #[test]
    fn inverse_matches_flight_md_for_px4() {
        // docs/model.md §10.2: first row of A⁻¹ = ¼[1, −1/ℓ, −1/ℓ, −1/κ]
        let f = px4().allocate(1.0, &Vec3::zeros());
        assert!(f.iter().all(|v| (v - 0.25).abs() < 1e-15));
        let f = px4().allocate(0.0, &Vec3::new(1.0, 0.0, 0.0));
        assert!((f[0] + 0.25 / 0.17).abs() < 1e-12 && (f[1] - 0.25 / 0.17).abs() < 1e-12);
        let f = px4().allocate(0.0, &Vec3::new(0.0, 0.0, 1.0));
        assert!((f[0] + 0.25 / 0.02).abs() < 1e-12 && (f[2] - 0.25 / 0.02).abs() < 1e-12);
    }

    const F_MAX: f64 = 5.0;

    proptest! {
        // inside the feasible set the prioritised allocation gives up nothing: the rotor
        // thrusts reproduce (T, τ) to 1e-9 (f64 round-off is ~1e-15 here)
        #[test]
        fn feasible_wrenches_are_reproduced(
            f in proptest::array::uniform4(0.0..F_MAX),
        ) {
            let m = px4();
            let (t, tau) = m.mix(&f);
            let a = m.allocate_prioritised(t, &tau, 0.0, F_MAX);
            let (t2, tau2) = m.mix(&a.thrusts);
            prop_assert!((t2 - t).abs() < 1e-9 && (tau2 - tau).norm() < 1e-9,
                "{t} {tau:?} -> {t2} {tau2:?}");
            prop_assert_eq!(a.roll_pitch_scale, 1.0);
        }

        // outside it: every rotor in bounds; roll/pitch kept exactly whenever roll/pitch
        // alone fits; yaw keeps its sign and never grows; the collective moves only when
        // a rotor would leave its bounds
        #[test]
        fn priority_holds_outside(
            t in -5.0..30.0f64,
            tx in -3.0..3.0f64, ty in -3.0..3.0f64, tz in -0.5..0.5f64,
        ) {
            let m = px4();
            let tau = Vec3::new(tx, ty, tz);
            let a = m.allocate_prioritised(t, &tau, 0.0, F_MAX);
            prop_assert!(a.thrusts.iter().all(|f| (0.0..=F_MAX).contains(f)));
            let (t2, tau2) = m.mix(&a.thrusts);
            // roll/pitch torque as allocated equals the scaled request
            prop_assert!((tau2.x - a.roll_pitch_scale * tx).abs() < 1e-9);
            prop_assert!((tau2.y - a.roll_pitch_scale * ty).abs() < 1e-9);
            // roll/pitch alone fits iff its spread 2(|τx| + |τy|)/(4ℓ) (all four sign
            // pairs occur in the X layout) is at most f_max − f_min
            let spread = 2.0 * (tx.abs() + ty.abs()) / (4.0 * 0.17);
            if spread <= F_MAX * (1.0 - 1e-12) {
                prop_assert_eq!(a.roll_pitch_scale, 1.0);
            }
            prop_assert!(tau2.z * tz >= -1e-12 && tau2.z.abs() <= tz.abs() + 1e-9);
            prop_assert!((t2 - (t + 4.0 * a.collective_shift)).abs() < 1e-9);
            // a feasible request is never altered
            let f = m.allocate(t, &tau);
            if f.iter().all(|v| (0.0..=F_MAX).contains(v)) {
                prop_assert!((t2 - t).abs() < 1e-9 && (tau2 - tau).norm() < 1e-9);
            }
        }
    }
}
