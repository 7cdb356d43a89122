//! PX4's body-rate loop (`lib/rate_control/rate_control.cpp`; docs/model.md §10.13):
//!
//!   τ_n = K_p∘(ω_sp − ω) + I − K_d∘ω̇_f,
//!   İ_i = f_i K_i,i e_i with f_i = max(0, 1 − (e_i/400°/s)²), |I_i| ≤ `int_lim`,
//!
//! where ω̇_f is the body rate's derivative low-passed at `d_cutoff` (PX4: a filter on the
//! gyro derivative, IMU_DGYRO_CUTOFF) and e_i stops integrating in the direction of a
//! saturated axis. PX4 takes the saturation from its control allocator; here an axis is
//! saturated when |τ_n,i| ≥ 1, the normalised limit (ours).

use crate::control::LawState;
use crate::math::Vec3;

/// The rate loop's gains, per axis (normalised torque per rad/s, per rad, per rad/s²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateGains {
    /// K_p.
    pub p: Vec3,
    /// K_i.
    pub i: Vec3,
    /// K_d.
    pub d: Vec3,
    /// Integrator limit per axis.
    pub int_lim: Vec3,
    /// Cutoff of the derivative's low-pass (Hz).
    pub d_cutoff: f64,
}

/// Offsets of the states: the integral I, then the low-passed rate ω_f.
const INT: usize = 0;
const WLP: usize = 3;
/// Number of states of the rate loop.
pub const STATES: usize = 6;

/// RateControl::update and updateIntegral: the normalised torque for body rate ω and
/// setpoint ω_sp; writes the states' rates into `st`.
pub fn update(g: &RateGains, omega: &Vec3, rate_sp: &Vec3, st: &mut LawState<'_>) -> Vec3 {
    let w_c = 2.0 * std::f64::consts::PI * g.d_cutoff;
    let int = Vec3::new(st.z[INT], st.z[INT + 1], st.z[INT + 2]);
    let w_f = Vec3::new(st.z[WLP], st.z[WLP + 1], st.z[WLP + 2]);
    let accel = (omega - w_f) * w_c;
    let err = rate_sp - omega;
    let torque = g.p.component_mul(&err) + int - g.d.component_mul(&accel);
    let limit_deg = 400f64.to_radians();
    for i in 0..3 {
        let mut e = err[i];
        if torque[i] >= 1.0 {
            e = e.min(0.0);
        }
        if torque[i] <= -1.0 {
            e = e.max(0.0);
        }
        let f = (1.0 - (e / limit_deg).powi(2)).max(0.0);
        let next = int[i] + f * g.i[i] * e * st.dt;
        if next.is_finite() {
            st.reach(INT + i, next.clamp(-g.int_lim[i], g.int_lim[i]));
        } else {
            st.z_dot[INT + i] = 0.0;
        }
        st.z_dot[WLP + i] = accel[i];
    }
    torque
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> RateGains {
        RateGains {
            p: Vec3::new(0.15, 0.15, 0.2),
            i: Vec3::new(0.2, 0.2, 0.1),
            d: Vec3::new(0.003, 0.003, 0.0),
            int_lim: Vec3::repeat(0.3),
            d_cutoff: 20.0,
        }
    }

    #[test]
    fn the_integral_is_limited_and_stops_at_saturation() {
        let g = gains();
        // an integral at its limit does not grow
        let z = [0.3, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut dz = [0.0; STATES];
        let mut st = LawState {
            z: &z,
            z_dot: &mut dz,
            dt: 0.001,
        };
        let t = update(&g, &Vec3::zeros(), &Vec3::new(1.0, 0.0, 0.0), &mut st);
        assert!((t.x - 0.45).abs() < 1e-15);
        assert_eq!(dz[0], 0.0);
        // a saturated axis does not integrate further, but may unwind
        let z = [0.0; STATES];
        let mut st = LawState {
            z: &z,
            z_dot: &mut dz,
            dt: 0.001,
        };
        update(&g, &Vec3::zeros(), &Vec3::new(10.0, -1.0, 0.0), &mut st);
        assert_eq!(dz[0], 0.0);
        // 1 rad/s on pitch: f = 1 − (1/6.98)², İ = 0.2 f
        let f = 1.0 - (1.0 / 400f64.to_radians()).powi(2);
        assert!((dz[1] + 0.2 * f).abs() < 1e-9, "{dz:?}");
    }
}
