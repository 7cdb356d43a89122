//! Airframe presets (`vehicle.preset`, beyond the paper): the three vehicles of RotorPy
//! 3.0.0, taken from `rotorpy/vehicles/{crazyflie,hummingbird,px4_sihsim_quadx}_params.py`
//! (docs/model.md §10.1): mass, principal inertia, rotor positions and spin directions, k_η,
//! k_m, τ_m and the rotor-speed limits, and RotorPy's aerodynamic coefficients
//! (`[vehicle.aero]`, [`super::aero`]), off as RotorPy's `aero=False` until
//! `vehicle.aero.enabled = true`; `vehicle.drag` is 0. Every value can be overridden in
//! the file; the preset is the base the `[vehicle]` table is merged over.

use super::{PlantModel, RotorParams, VehicleParams};
use crate::plant::allocation::AllocationMode;
use serde::{Deserialize, Serialize};

/// A published airframe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Bitcraze Crazyflie 2.x (`crazyflie_params.py`: Forster 2015 k_η, k_m; motor delay
    /// Eschmann et al. 2024).
    Crazyflie,
    /// AscTec Hummingbird (`hummingbird_params.py`: UNM thesis, IEEE 7991501).
    Hummingbird,
    /// PX4 SIH quad-x (`px4_sihsim_quadx_params.py`: SIH_MASS, SIH_I*, SIH_T_MAX,
    /// SIH_Q_MAX, SIH_T_TAU).
    Px4Quadx,
}

/// RotorPy's 0.70710678118 (its rotor_pos factor, not exactly 1/√2).
#[allow(clippy::approx_constant)]
const S: f64 = 0.70710678118;

impl Preset {
    /// All presets, in the order of the docs.
    pub const ALL: [Preset; 3] = [Preset::Crazyflie, Preset::Hummingbird, Preset::Px4Quadx];

    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Crazyflie => "crazyflie",
            Preset::Hummingbird => "hummingbird",
            Preset::Px4Quadx => "px4-quadx",
        }
    }

    /// The vehicle parameters of this airframe (rotor-speed model, no drag).
    pub fn params(self) -> VehicleParams {
        // (mass, J, radial arm, positions, directions, k_η, k_m, τ_m, ω_max)
        let x = |d: f64| {
            [
                [d * S, d * S],
                [d * S, -d * S],
                [-d * S, -d * S],
                [-d * S, d * S],
            ]
        };
        // RotorPy's aerodynamic coefficients (c_D, k_d, k_z, k_h, k_flap), off until enabled
        let (parasitic, rotor_drag, induced_inflow, translational_lift) = match self {
            Preset::Crazyflie => ([0.0; 3], 10.2506e-07, 7.553e-07, 0.0),
            Preset::Hummingbird => ([0.5e-2, 0.5e-2, 1e-2], 1.19e-04, 2.32e-04, 3.39e-3),
            Preset::Px4Quadx => ([1e-2; 3], 0.0, 0.0, 0.0),
        };
        let aero = super::Aero {
            enabled: false,
            parasitic,
            rotor_drag,
            induced_inflow,
            translational_lift,
            flapping: 0.0,
        };
        let (mass, inertia, arm, positions, directions, k_eta, k_m, tau_m, w_max) = match self {
            Preset::Crazyflie => (
                0.03,
                [1.43e-5, 1.43e-5, 2.89e-5],
                0.043,
                x(0.043),
                [1.0, -1.0, 1.0, -1.0],
                2.3e-8,
                7.8e-10,
                0.072,
                2500.0,
            ),
            Preset::Hummingbird => (
                0.5,
                [3.65e-3, 3.68e-3, 7.03e-3],
                0.17,
                x(0.17),
                [1.0, -1.0, 1.0, -1.0],
                5.57e-6,
                1.36e-7,
                0.005,
                1500.0,
            ),
            Preset::Px4Quadx => {
                let d = 0.17;
                (
                    1.0,
                    [0.025, 0.025, 0.030],
                    d * std::f64::consts::SQRT_2,
                    [[d, -d], [-d, d], [d, d], [-d, -d]],
                    [-1.0, -1.0, 1.0, 1.0],
                    5e-6,
                    1e-7,
                    0.05,
                    1000.0,
                )
            }
        };
        VehicleParams {
            preset: Some(self),
            mass,
            gravity: 9.81,
            drag: [0.0; 3],
            inertia,
            arm,
            model: PlantModel::RotorSpeed,
            aero,
            rotors: RotorParams {
                time_constant: tau_m,
                thrust_coefficient: k_eta,
                moment_coefficient: k_m,
                min_speed: 0.0,
                max_speed: w_max,
                positions: Some(positions),
                directions,
                allocation: AllocationMode::Plain,
                ..RotorParams::default()
            },
            ..VehicleParams::default()
        }
    }

    /// RotorPy SE3Control's attitude gains (kp_att s⁻², kd_att s⁻¹) for this airframe
    /// (`quadrotor_control.py:61-62`; px4's file has none: the defaults 310, 57).
    pub fn attitude_gains(self) -> (f64, f64) {
        match self {
            Preset::Hummingbird => (544.0, 46.64),
            Preset::Crazyflie | Preset::Px4Quadx => (310.0, 57.0),
        }
    }
}

/// Replaces a `[vehicle]` table that names a known preset by the preset's parameters with
/// the table merged over them (so every preset value can be overridden). An unknown name
/// is left for deserialization to report (with the allowed names).
pub fn expand(vehicle: &mut toml::Table, merge: impl Fn(&mut toml::Table, toml::Table)) {
    let Some(name) = vehicle.get("preset").and_then(|v| v.as_str()) else {
        return;
    };
    let Some(preset) = Preset::ALL.into_iter().find(|p| p.name() == name) else {
        return;
    };
    let Ok(toml::Value::Table(mut base)) = toml::Value::try_from(preset.params()) else {
        return;
    };
    // the aerodynamic coefficients are written back only when on: the base carries them
    if let Ok(aero) = toml::Value::try_from(preset.params().aero) {
        base.insert("aero".into(), aero);
    }
    merge(&mut base, std::mem::take(vehicle));
    *vehicle = base;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::RotorSpeedQuadrotor;

    #[test]
    fn hover_thrust_and_speed_match_hand_computed_numbers() {
        // m g / 4 and √(m g / 4 k_η) computed by hand (Python's math.sqrt of
        // 0.073575/2.3e-8, 1.22625/5.57e-6, 2.4525/5e-6; docs/model.md §10.1 lists them rounded)
        let cases = [
            (Preset::Crazyflie, 0.073575, 1788.5505426121624),
            (Preset::Hummingbird, 1.22625, 469.2042233735731),
            (Preset::Px4Quadx, 2.4525, 700.3570517957252),
        ];
        for (p, f, w) in cases {
            let (fh, wh) = RotorSpeedQuadrotor::new(p.params()).hover();
            assert!((fh - f).abs() < 1e-15, "{p:?}: {fh} vs {f}");
            // 1e-9 rad/s: a few ulp of f64 at 10³
            assert!((wh - w).abs() < 1e-9, "{p:?}: {wh} vs {w}");
        }
        // 0.03 × 9.81 / 4 = 0.073575 N for the crazyflie → 1788.55 rad/s = 71.5 % of ω_max
        let (_, w) = RotorSpeedQuadrotor::new(Preset::Crazyflie.params()).hover();
        assert!((w / 2500.0 - 0.7154).abs() < 1e-4);
    }

    #[test]
    fn hover_is_an_equilibrium_of_every_preset() {
        use crate::math::Vec3;
        use crate::plant::{Actuation, Kinematics, Plant};
        for p in Preset::ALL {
            let b = RotorSpeedQuadrotor::new(p.params());
            let mut x = [0.0; 17];
            b.init(&Kinematics::at_rest(Vec3::zeros()), &mut x);
            let m = p.params().mass;
            let u = b.hold(&x, &Actuation::new(m * 9.81, Vec3::zeros()));
            assert!(!u.rotor_clamped, "{p:?}");
            let mut dx = [1.0; 17];
            b.derivative(&x, &u, &Vec3::zeros(), &mut dx);
            // 1e-12: round-off of k_η ω² against m g / 4
            assert!(dx.iter().all(|d| d.abs() < 1e-12), "{p:?}: {dx:?}");
        }
    }
}
