//! Beyond the paper (docs/model.md §10.14): the aerodynamic wrench of one airframe moving
//! through air, RotorPy 3.0.0's model (`Multirotor.compute_body_wrench` with `aero=True`):
//! with v_b = Rᵀ(Ṗ − w) the body airspeed, ω the body rates and r_i the rotor positions,
//! each rotor sees v_i = v_b + ω × r_i and
//!
//! - parasitic drag at the centre of mass D = −‖v_b‖ diag(c_Dx, c_Dy, c_Dz) v_b;
//! - rotor drag (H force) at hub i, H_i = −ω_i diag(k_d, k_d, k_z) v_i, with moment r_i × H_i;
//! - translational lift: rotor i's thrust gains k_h (v_i,x² + v_i,y²), with its moment
//!   r_i × (0, 0, ·) and no yaw moment;
//! - blade flapping M_i = −k_flap ω_i (v_i × e₃).
//!
//! `[vehicle.aero]`; the presets carry RotorPy's coefficients for their airframe, off until
//! `enabled = true`. Written once for any [`Real`].

use crate::math::{Real, V3};
use serde::{Deserialize, Serialize};

/// `[vehicle.aero]`: the coefficients of the model (RotorPy's names in brackets).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Aero {
    /// Whether the model acts (rotor-speed plant only). Default false.
    pub enabled: bool,
    /// Parasitic drag coefficients along body x, y, z (N/(m/s)²) [c_Dx, c_Dy, c_Dz].
    pub parasitic: [f64; 3],
    /// Rotor drag coefficient (N/(rad/s · m/s) = kg/rad) [k_d].
    pub rotor_drag: f64,
    /// Induced-inflow coefficient, the rotor drag along body z (kg/rad) [k_z].
    pub induced_inflow: f64,
    /// Translational-lift coefficient (N/(m/s)²) [k_h].
    pub translational_lift: f64,
    /// Blade-flapping moment coefficient (N·m/(rad/s · m/s)) [k_flap].
    pub flapping: f64,
}

/// What the model adds to the rotors' wrench, in the body frame.
#[derive(Debug, Clone, Copy)]
pub struct AeroWrench<R: Real> {
    /// Parasitic drag plus the rotors' H forces (N).
    pub force: V3<R>,
    /// The H forces' moments plus blade flapping (N·m).
    pub torque: V3<R>,
    /// Translational lift of each rotor (N), added to its thrust.
    pub lift: [R; 4],
}

impl Aero {
    /// Whether the model is off (then the table is not written back).
    pub fn is_off(&self) -> bool {
        !self.enabled
    }

    /// The wrench on rotors at body positions `positions` (x, y; z = 0) spinning at
    /// `speeds` (rad/s), for body airspeed `v_b` (m/s) and body rates `omega` (rad/s).
    #[inline(always)]
    pub fn wrench<R: Real>(
        &self,
        positions: &[[f64; 2]; 4],
        v_b: &V3<R>,
        omega: &V3<R>,
        speeds: &[R; 4],
    ) -> AeroWrench<R> {
        let [cx, cy, cz] = self.parasitic;
        let speed = v_b.norm();
        let mut force = V3::new(
            -(speed * v_b.x * cx),
            -(speed * v_b.y * cy),
            -(speed * v_b.z * cz),
        );
        let mut torque = V3::zero();
        let mut lift = [R::zero(); 4];
        for i in 0..4 {
            let r = V3::new(
                R::splat(positions[i][0]),
                R::splat(positions[i][1]),
                R::zero(),
            );
            let v = v_b.plus(&omega.cross(&r));
            let w = speeds[i];
            let h = V3::new(
                -(w * v.x * self.rotor_drag),
                -(w * v.y * self.rotor_drag),
                -(w * v.z * self.induced_inflow),
            );
            force = force.plus(&h);
            // v × e₃ = (v_y, −v_x, 0)
            let flap = V3::new(
                -(w * v.y * self.flapping),
                w * v.x * self.flapping,
                R::zero(),
            );
            torque = torque.plus(&r.cross(&h)).plus(&flap);
            lift[i] = (v.x * v.x + v.y * v.y) * self.translational_lift;
        }
        AeroWrench {
            force,
            torque,
            lift,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    fn x_quad(d: f64) -> [[f64; 2]; 4] {
        [[d, d], [d, -d], [-d, -d], [-d, d]]
    }

    /// Hand values: at rest in still air nothing acts; a 10 m/s body-x airspeed on a
    /// vehicle with c_Dx = 0.01 and hovering rotors of k_d = 1e-4 at 500 rad/s gives
    /// D_x = −0.01 · 10 · 10 = −1 N and H_x = −4 · 500 · 1e-4 · 10 = −2 N, a lift of
    /// k_h · 100 per rotor, and no moment (the rotors are symmetric about the centre).
    #[test]
    fn wrench_matches_hand_values() {
        let a = Aero {
            enabled: true,
            parasitic: [0.01, 0.02, 0.03],
            rotor_drag: 1e-4,
            induced_inflow: 2e-4,
            translational_lift: 3e-3,
            flapping: 0.0,
        };
        let p = x_quad(0.1);
        let w = [500.0; 4];
        let still = a.wrench(&p, &V3::splat(&Vec3::zeros()), &V3::zero(), &w);
        assert_eq!((still.force.norm(), still.torque.norm()), (0.0, 0.0));
        let f = a.wrench(&p, &V3::splat(&Vec3::new(10.0, 0.0, 0.0)), &V3::zero(), &w);
        assert!((f.force.x - (-1.0 - 2.0)).abs() < 1e-12, "{:?}", f.force);
        assert!(f.force.y.abs() < 1e-15 && f.force.z.abs() < 1e-15);
        assert!(f.torque.norm() < 1e-15, "{:?}", f.torque);
        assert!(f.lift.iter().all(|l| (l - 0.3).abs() < 1e-15));
        // a vertical descent at 2 m/s: D_z = −0.03 · 2 · (−2) = +0.12 N, H_z = +4 · 500 · 2e-4 · 2
        let d = a.wrench(&p, &V3::splat(&Vec3::new(0.0, 0.0, -2.0)), &V3::zero(), &w);
        assert!((d.force.z - (0.12 + 0.8)).abs() < 1e-12, "{:?}", d.force);
        assert!(d.lift.iter().all(|l| *l == 0.0));
    }

    /// A yaw rate ω_z moves each hub tangentially at ω_z ℓ: the H forces cancel in sum but
    /// each opposes its hub's motion, giving a yaw moment −4 k_d ω ω_z ℓ² (ℓ the radial
    /// arm); a flapping coefficient adds no net moment then (the tangential airspeeds of
    /// opposite rotors cancel).
    #[test]
    fn a_yaw_rate_meets_rotor_drag_as_a_yaw_moment() {
        let a = Aero {
            enabled: true,
            rotor_drag: 1e-4,
            flapping: 1e-5,
            ..Aero::default()
        };
        let (d, wz, w) = (0.1, 2.0, 400.0);
        let f = a.wrench(
            &x_quad(d),
            &V3::zero(),
            &V3::splat(&Vec3::new(0.0, 0.0, wz)),
            &[w; 4],
        );
        let l2 = 2.0 * d * d;
        assert!(f.force.norm() < 1e-15, "{:?}", f.force);
        assert!(
            (f.torque.z + 4.0 * 1e-4 * w * wz * l2).abs() < 1e-12,
            "{:?}",
            f.torque
        );
        assert!(f.torque.x.abs() < 1e-15 && f.torque.y.abs() < 1e-15);
    }
}
