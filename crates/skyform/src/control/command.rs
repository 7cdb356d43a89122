//! Thrust and desired attitude from the thrust acceleration U (eq 11–12), with the
//! command guard (docs/model.md §5.2).

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// Limits applied to U before extraction. Default: u_z floored at 1 m/s², no tilt or
/// thrust limit. `uz_floor = false` with no limits is the paper as written.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CommandGuard {
    /// Floor the u_z used for T and A_d at `uz_min`. \[choice\] on.
    pub uz_floor: bool,
    /// The floor (m/s²). \[choice\] 1.
    pub uz_min: f64,
    /// Limit on |φ_d| and |θ_d| (degrees). Default: none.
    pub max_tilt_deg: Option<f64>,
    /// Limit on T (N). Default: none.
    pub max_thrust: Option<f64>,
}

impl Default for CommandGuard {
    fn default() -> Self {
        Self {
            uz_floor: true,
            uz_min: 1.0,
            max_tilt_deg: None,
            max_thrust: None,
        }
    }
}

impl CommandGuard {
    /// No guard at all: the paper as written.
    pub fn off() -> Self {
        Self {
            uz_floor: false,
            uz_min: 1.0,
            max_tilt_deg: None,
            max_thrust: None,
        }
    }
}

/// Thrust and desired attitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// T (N).
    pub thrust: f64,
    /// A_d = [φ_d, θ_d, ψ_d] (rad).
    pub attitude: Vec3,
    /// True when a guard changed the command.
    pub guarded: bool,
    /// True when the command is infeasible as written: u_z ≤ 0 (the airframe would have to
    /// fly inverted) or U = 0 (T = 0 gives no attitude).
    pub infeasible: bool,
}

/// Extracts (T, φ_d, θ_d) from U for the yaw ψ_d (eq 11–12, errata 2 applied).
///
/// ```
/// use skyform::control::{extract, CommandGuard};
/// use skyform::math::Vec3;
/// // hover: U = [0, 0, g] gives T = m g, level attitude
/// let c = extract(&Vec3::new(0.0, 0.0, 9.81), 0.0, 1.1, &CommandGuard::default());
/// assert!((c.thrust - 1.1 * 9.81).abs() < 1e-12);
/// assert_eq!(c.attitude, Vec3::zeros());
/// ```
pub fn extract(u: &Vec3, yaw_d: f64, mass: f64, guard: &CommandGuard) -> Command {
    let mut guarded = false;
    let mut uu = *u;
    // on the command as written: the floor below hides it, it does not remove it
    let infeasible = u.z <= 0.0;
    if guard.uz_floor && uu.z < guard.uz_min {
        uu.z = guard.uz_min;
        guarded = true;
    }
    let t = mass * uu.norm();
    if t == 0.0 || !t.is_finite() {
        return Command {
            thrust: 0.0,
            attitude: Vec3::new(0.0, 0.0, yaw_d),
            guarded,
            infeasible: true,
        };
    }
    let (s, c) = yaw_d.sin_cos();
    let mut roll = (mass * (uu.x * s - uu.y * c) / t).clamp(-1.0, 1.0).asin();
    let mut pitch = (uu.x * c + uu.y * s).atan2(uu.z);
    if let Some(max) = guard.max_tilt_deg.map(f64::to_radians) {
        if roll.abs() > max || pitch.abs() > max {
            roll = roll.clamp(-max, max);
            pitch = pitch.clamp(-max, max);
            guarded = true;
        }
    }
    let mut thrust = t;
    if let Some(max) = guard.max_thrust {
        if thrust > max {
            thrust = max;
            guarded = true;
        }
    }
    Command {
        thrust,
        attitude: Vec3::new(roll, pitch, yaw_d),
        guarded,
        infeasible,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::thrust_direction;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn round_trip_reproduces_u(ux in -20.0f64..20.0, uy in -20.0f64..20.0, uz in 0.01f64..30.0,
                                   yaw in -3.1f64..3.1) {
            let u = Vec3::new(ux, uy, uz);
            let c = extract(&u, yaw, 1.1, &CommandGuard::off());
            let back = thrust_direction(&c.attitude) * (c.thrust / 1.1);
            prop_assert!((back - u).norm() <= 1e-9 * u.norm(), "{u:?} -> {back:?}");
            prop_assert!(!c.infeasible && !c.guarded);
        }
    }

    #[test]
    fn floor_guards_negative_uz() {
        let u = Vec3::new(3.0, 0.0, -2.0);
        let off = extract(&u, 0.0, 1.1, &CommandGuard::off());
        assert!(off.infeasible);
        assert!(
            off.attitude.y > std::f64::consts::FRAC_PI_2,
            "inverted pitch {}",
            off.attitude.y
        );
        // the floor lifts u_z to 1 m/s²; the command as written was still infeasible
        let on = extract(&u, 0.0, 1.1, &CommandGuard::default());
        assert!(on.guarded && on.infeasible);
        assert!((on.attitude.y - 3f64.atan2(1.0)).abs() < 1e-12);
        // below the floor but positive: guarded, feasible
        let low = extract(
            &Vec3::new(3.0, 0.0, 0.5),
            0.0,
            1.1,
            &CommandGuard::default(),
        );
        assert!(low.guarded && !low.infeasible);
    }

    #[test]
    fn zero_u_is_reported_not_nan() {
        let c = extract(&Vec3::zeros(), 0.0, 1.1, &CommandGuard::off());
        assert!(c.infeasible);
        assert_eq!(c.thrust, 0.0);
        assert!(c.attitude.iter().all(|x| x.is_finite()));
    }

    #[test]
    fn tilt_and_thrust_limits() {
        let g = CommandGuard {
            uz_floor: true,
            uz_min: 1.0,
            max_tilt_deg: Some(20.0),
            max_thrust: Some(15.0),
        };
        let c = extract(&Vec3::new(30.0, 0.0, 9.81), 0.0, 1.1, &g);
        assert!(c.guarded);
        assert!((c.attitude.y - 20f64.to_radians()).abs() < 1e-12);
        assert_eq!(c.thrust, 15.0);
    }
}
