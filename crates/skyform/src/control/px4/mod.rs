//! Beyond the paper: PX4's multicopter cascade (docs/model.md §10.13), the practitioner's
//! baseline, `controller.position.kind = "px4"` and `controller.attitude.kind = "px4"`.
//!
//! - [`position`]: `mc_pos_control`'s `PositionControl` — position P → velocity PID with
//!   anti-windup → acceleration → a normalised thrust vector under PX4's tilt and thrust
//!   limits;
//! - [`attitude`]: `mc_att_control`'s `AttitudeControl` — P on the quaternion error with
//!   reduced yaw weight → body-rate setpoint;
//! - [`rate`]: `rate_control`'s `RateControl` — rate PID → normalised torque.
//!
//! PX4 works in normalised units: thrust and torque in [−1, 1] of what the actuators
//! give. [`Airframe`] maps them onto the airframe's rotors exactly as PX4's pseudo-inverse
//! control allocation does with its default normalisation (docs/model.md §10.13).
//!
//! The integrators and derivative filters are states of the world's state vector
//! ([`super::LawState`]): their rates are computed once per step and held over it, so one
//! step is PX4's forward-Euler update at the simulation's `dt`.

pub mod attitude;
pub mod position;
pub mod rate;

pub use attitude::Px4Attitude;
pub use position::Px4Position;

use crate::math::Vec3;
use crate::plant::{PlantModel, VehicleParams};

/// What PX4's normalised thrust and torque are on one airframe (docs/model.md §10.13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Airframe {
    /// Total thrust at normalised thrust 1: 4 f_max (N).
    pub thrust_max: f64,
    /// Body torque at normalised torque 1 per axis (N·m).
    pub torque_max: Vec3,
    /// Nominal principal inertia J (kg·m²).
    pub inertia: Vec3,
}

impl Airframe {
    /// The map of a rotor-speed vehicle (what the controller knows: nominal parameters).
    /// PX4's allocation B maps the four normalised rotor commands u ∈ [0, 1] to the
    /// wrench; with f_i = f_max u_i, B = A diag(f_max) and its inverse is A⁻¹/f_max. PX4
    /// scales the roll and pitch columns of B⁻¹ by one factor s = max over the two of
    /// √(‖column‖²/(n/2)) (n rotors acting on the axis) and the yaw column by its largest
    /// entry, so normalised torque 1 is 1/s N·m. `None` off the rotor-speed model or with
    /// a singular mixer.
    pub fn of(v: &VehicleParams) -> Option<Self> {
        if v.model != PlantModel::RotorSpeed {
            return None;
        }
        let mixer = crate::plant::rotor::mixer_of(v)?;
        let r = &v.rotors;
        let f_max = r.thrust_coefficient * r.max_speed * r.max_speed;
        if !(f_max.is_finite() && f_max > 0.0) {
            return None;
        }
        // columns of B⁻¹ = A⁻¹ / f_max for roll, pitch, yaw
        let column = |axis: usize| {
            let mut tau = Vec3::zeros();
            tau[axis] = 1.0;
            mixer.allocate(0.0, &tau).map(|f| f / f_max)
        };
        let rp_scale = |c: [f64; 4]| {
            let n = c.iter().filter(|x| x.abs() > 1e-3).count().max(1) as f64;
            (c.iter().map(|x| x * x).sum::<f64>() / (n / 2.0)).sqrt()
        };
        let s_rp = rp_scale(column(0)).max(rp_scale(column(1)));
        let s_yaw = column(2).iter().fold(f64::NEG_INFINITY, |m, x| m.max(*x));
        if !(s_rp > 0.0 && s_yaw > 0.0) {
            return None;
        }
        Some(Self {
            thrust_max: 4.0 * f_max,
            torque_max: Vec3::new(1.0 / s_rp, 1.0 / s_rp, 1.0 / s_yaw),
            inertia: Vec3::from(v.inertia),
        })
    }

    /// The hover thrust m g / (4 f_max): what PX4's hover-thrust estimator converges to.
    pub fn hover_thrust(&self, mass: f64, gravity: f64) -> f64 {
        mass * gravity / self.thrust_max
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::Preset;

    #[test]
    fn the_normalisation_matches_the_hand_computed_x_layouts() {
        // square X, rotors at (±ℓ, ±ℓ): normalised roll torque 1 = f_max √(2 Σ y²) =
        // f_max √(8 ℓ²); yaw 1 = 4 κ f_max
        for p in Preset::ALL {
            let v = p.params();
            let a = Airframe::of(&v).unwrap();
            let r = &v.rotors;
            let f_max = r.thrust_coefficient * r.max_speed * r.max_speed;
            let l = r.positions.unwrap()[0][0].abs();
            let kappa = r.moment_coefficient / r.thrust_coefficient;
            assert!((a.thrust_max - 4.0 * f_max).abs() < 1e-12 * a.thrust_max);
            let rp = f_max * (8.0 * l * l).sqrt();
            assert!((a.torque_max.x - rp).abs() < 1e-9 * rp, "{p:?}: {a:?}");
            assert_eq!(a.torque_max.x, a.torque_max.y);
            let yaw = 4.0 * kappa * f_max;
            assert!((a.torque_max.z - yaw).abs() < 1e-9 * yaw, "{p:?}: {a:?}");
        }
        // px4-quadx by hand: f_max = 5e-6 · 1000² = 5 N, ℓ = 0.17 m → 5 √(8 · 0.0289)
        let a = Airframe::of(&Preset::Px4Quadx.params()).unwrap();
        assert!((a.torque_max.x - 2.404163).abs() < 1e-6, "{a:?}");
        assert!((a.hover_thrust(1.0, 9.81) - 0.4905).abs() < 1e-12);
        assert!(Airframe::of(&VehicleParams::default()).is_none());
    }
}
