//! PX4's position and velocity loops (`mc_pos_control/PositionControl/PositionControl.cpp`,
//! `ControlMath.cpp`; docs/model.md §10.13), written in skyform's frame (ENU, z up) where
//! PX4 writes NED: a PX4 "down" is skyform's −z.
//!
//! v_sp = K_p∘(ξ^d − P) + ξ̇^d (horizontal speed ≤ `xy_vel_max` with the position term kept
//! first, vertical within [−`z_vel_max_dn`, `z_vel_max_up`]);
//! a_sp = ξ̈^d + K_v∘(v_sp − Ṗ) + I − K_d∘v̇ (v̇ the velocity's derivative low-passed at
//! `veld_lp`); then the thrust vector (tilt ≤ `tiltmax_air`, collective ≥ `thr_min`,
//! vertical first with a horizontal margin `thr_xy_marg`, ‖thrust‖ ≤ `thr_max`) and the
//! integrator İ = K_i∘e_v with PX4's two anti-windups: vertical — e_v,z = 0 while the
//! thrust is at a limit and the error pushes further; horizontal — tracking anti-windup
//! e_v,xy −= (2/K_v,xy)(a_sp,xy − g/T_h · thrust_xy) (Rundqwist 1990); |I_z| ≤ g.

use crate::control::LawState;
use crate::control::{PositionControl, Surface};
use crate::math::Vec3;
use crate::plant::{Kinematics, NominalModel};
use crate::reference::RefPoint;
use serde::{Deserialize, Serialize};

/// PX4's position-control gains and limits (`controller.position.kind = "px4"`), each
/// key the PX4 parameter's name without `MPC_`, in lower case; defaults are PX4's
/// (`multicopter_position_control_gain_params.yaml`, `..._limits_params.yaml`,
/// `multicopter_position_control_params.yaml`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Px4Position {
    /// MPC_XY_P (1/s): horizontal velocity setpoint per metre of error. PX4: 0.95.
    pub xy_p: f64,
    /// MPC_Z_P (1/s). PX4: 1.
    pub z_p: f64,
    /// MPC_XY_VEL_P_ACC (1/s): m/s² per m/s of velocity error. PX4: 1.8.
    pub xy_vel_p_acc: f64,
    /// MPC_XY_VEL_I_ACC (1/s²). PX4: 0.4.
    pub xy_vel_i_acc: f64,
    /// MPC_XY_VEL_D_ACC (—): m/s² per m/s² of the velocity's derivative. PX4: 0.2.
    pub xy_vel_d_acc: f64,
    /// MPC_Z_VEL_P_ACC (1/s). PX4: 4.
    pub z_vel_p_acc: f64,
    /// MPC_Z_VEL_I_ACC (1/s²). PX4: 2.
    pub z_vel_i_acc: f64,
    /// MPC_Z_VEL_D_ACC (—). PX4: 0.
    pub z_vel_d_acc: f64,
    /// MPC_XY_VEL_MAX (m/s). PX4: 12.
    pub xy_vel_max: f64,
    /// MPC_Z_VEL_MAX_UP (m/s). PX4: 3.
    pub z_vel_max_up: f64,
    /// MPC_Z_VEL_MAX_DN (m/s). PX4: 1.5.
    pub z_vel_max_dn: f64,
    /// MPC_TILTMAX_AIR (deg). PX4: 45.
    pub tiltmax_air: f64,
    /// MPC_THR_MIN (normalised). PX4: 0.12.
    pub thr_min: f64,
    /// MPC_THR_MAX (normalised). PX4: 1.
    pub thr_max: f64,
    /// MPC_THR_XY_MARG (normalised). PX4: 0.3.
    pub thr_xy_marg: f64,
    /// MPC_VELD_LP (Hz): cutoff of the velocity-derivative low-pass. PX4: 5.
    pub veld_lp: f64,
    /// MPC_THR_HOVER (normalised); `None` = the airframe's m g / T_max, where PX4's
    /// hover-thrust estimator converges. PX4's initial value: 0.5.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thr_hover: Option<f64>,
}

impl Default for Px4Position {
    fn default() -> Self {
        Self {
            xy_p: 0.95,
            z_p: 1.0,
            xy_vel_p_acc: 1.8,
            xy_vel_i_acc: 0.4,
            xy_vel_d_acc: 0.2,
            z_vel_p_acc: 4.0,
            z_vel_i_acc: 2.0,
            z_vel_d_acc: 0.0,
            xy_vel_max: 12.0,
            z_vel_max_up: 3.0,
            z_vel_max_dn: 1.5,
            tiltmax_air: 45.0,
            thr_min: 0.12,
            thr_max: 1.0,
            thr_xy_marg: 0.3,
            veld_lp: 5.0,
            thr_hover: None,
        }
    }
}

/// Offsets of the law's states: the velocity integral I (m/s²), then the low-passed
/// velocity v_f (m/s) whose rate is the filtered derivative.
const INT: usize = 0;
const VLP: usize = 3;
/// Number of states of the position law.
pub const STATES: usize = 6;

/// One evaluation of the cascade's outer part.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Output {
    /// Normalised thrust vector (inertial, ENU).
    pub thrust: Vec3,
    /// Velocity setpoint v_sp (m/s).
    pub vel_sp: Vec3,
    /// Acceleration setpoint a_sp before the thrust limits (m/s²).
    pub acc_sp: Vec3,
}

/// ControlMath::constrainXY: v0 + v1 if it fits in `max`; else v0 kept (scaled to `max`
/// if alone too long) and as much of v1 as fits.
pub fn constrain_xy(v0: [f64; 2], v1: [f64; 2], max: f64) -> [f64; 2] {
    let sum = [v0[0] + v1[0], v0[1] + v1[1]];
    let n = |v: [f64; 2]| v[0].hypot(v[1]);
    if n(sum) <= max {
        return sum;
    }
    let n0 = n(v0);
    if n0 >= max {
        return if n0 > 0.0 {
            [v0[0] / n0 * max, v0[1] / n0 * max]
        } else {
            [0.0, 0.0]
        };
    }
    // |v0 + s v1| = max for s ∈ [0, 1]
    let a = v1[0] * v1[0] + v1[1] * v1[1];
    let b = 2.0 * (v0[0] * v1[0] + v0[1] * v1[1]);
    let c = n0 * n0 - max * max;
    let s = (-b + (b * b - 4.0 * a * c).max(0.0).sqrt()) / (2.0 * a);
    [v0[0] + s * v1[0], v0[1] + s * v1[1]]
}

/// ControlMath::limitTilt: turns the unit vector `b` toward +z so its angle from +z is
/// at most `max` (rad).
pub fn limit_tilt(b: &Vec3, max: f64) -> Vec3 {
    let dot = b.z.clamp(-1.0, 1.0);
    let angle = dot.acos().min(max);
    let mut rejection = Vec3::new(b.x, b.y, 0.0);
    if rejection.norm_squared() < f32::EPSILON as f64 {
        rejection.x = 1.0;
    }
    Vec3::z() * angle.cos() + rejection.normalize() * angle.sin()
}

impl Px4Position {
    fn pos_gain(&self) -> Vec3 {
        Vec3::new(self.xy_p, self.xy_p, self.z_p)
    }

    fn gains(&self) -> (Vec3, Vec3, Vec3) {
        let xyz = |xy: f64, z: f64| Vec3::new(xy, xy, z);
        (
            xyz(self.xy_vel_p_acc, self.z_vel_p_acc),
            xyz(self.xy_vel_i_acc, self.z_vel_i_acc),
            xyz(self.xy_vel_d_acc, self.z_vel_d_acc),
        )
    }

    /// The hover thrust T_h used to scale acceleration to thrust: `thr_hover` or
    /// m g / T_max with T_max the rotors' total thrust (the nominal model's).
    pub fn hover(&self, model: &NominalModel) -> f64 {
        self.thr_hover
            .unwrap_or(model.mass * model.gravity / model.thrust_range.1)
    }

    /// PositionControl::_positionControl: v_sp.
    pub fn velocity_setpoint(&self, k: &Kinematics, d: &RefPoint) -> Vec3 {
        let from_pos = self.pos_gain().component_mul(&(d.p - k.position));
        let xy = constrain_xy([from_pos.x, from_pos.y], [d.v.x, d.v.y], self.xy_vel_max);
        let z = (from_pos.z + d.v.z).clamp(-self.z_vel_max_dn, self.z_vel_max_up);
        Vec3::new(xy[0], xy[1], z)
    }

    /// PositionControl::_accelerationControl: the thrust vector of a_sp — its direction
    /// (a_x, a_y, g) tilt-limited, its collective (a_z T_h/g + T_h)/cos(tilt) ≥ `thr_min`.
    pub fn thrust_of(&self, acc: &Vec3, g: f64, hover: f64) -> Vec3 {
        let b = limit_tilt(
            &Vec3::new(acc.x, acc.y, g).normalize(),
            self.tiltmax_air.to_radians(),
        );
        let collective = ((acc.z * hover / g + hover) / b.z).max(self.thr_min);
        b * collective
    }

    /// The cascade's outer part with states `st` (I, v_f): the thrust vector and the
    /// states' rates. `g` is gravity (m/s²), `hover` T_h.
    pub fn step(
        &self,
        k: &Kinematics,
        d: &RefPoint,
        g: f64,
        hover: f64,
        st: &mut LawState<'_>,
    ) -> Output {
        let (kp, ki, kd) = self.gains();
        let int = Vec3::new(st.z[INT], st.z[INT + 1], st.z[INT + 2]);
        let v_f = Vec3::new(st.z[VLP], st.z[VLP + 1], st.z[VLP + 2]);
        let w_c = 2.0 * std::f64::consts::PI * self.veld_lp;
        let vel_dot = (k.velocity - v_f) * w_c;
        let vel_sp = self.velocity_setpoint(k, d);
        let mut e_v = vel_sp - k.velocity;
        let acc_sp = d.a + kp.component_mul(&e_v) + int - kd.component_mul(&vel_dot);
        let mut thr = self.thrust_of(&acc_sp, g, hover);

        // vertical anti-windup: no integration toward a saturated thrust
        if (thr.z <= self.thr_min && e_v.z <= 0.0) || (thr.z >= self.thr_max && e_v.z >= 0.0) {
            e_v.z = 0.0;
        }
        // vertical first, keeping a horizontal margin
        let xy_norm = thr.x.hypot(thr.y);
        let max2 = self.thr_max * self.thr_max;
        let allocated_xy = xy_norm.min(self.thr_xy_marg);
        thr.z = thr
            .z
            .min((max2 - allocated_xy * allocated_xy).max(0.0).sqrt());
        let xy_left = max2 - thr.z * thr.z;
        let xy_max = if xy_left > 0.0 { xy_left.sqrt() } else { 0.0 };
        if xy_norm > xy_max {
            thr.x *= xy_max / xy_norm;
            thr.y *= xy_max / xy_norm;
        }
        // horizontal tracking anti-windup
        let arw = 2.0 / self.xy_vel_p_acc;
        let scale = g / hover;
        e_v.x -= arw * (acc_sp.x - thr.x * scale);
        e_v.y -= arw * (acc_sp.y - thr.y * scale);

        let next = int + ki.component_mul(&e_v) * st.dt;
        st.reach(INT, next.x);
        st.reach(INT + 1, next.y);
        st.reach(INT + 2, next.z.clamp(-g, g));
        for i in 0..3 {
            st.z_dot[VLP + i] = vel_dot[i];
        }
        Output {
            thrust: thr,
            vel_sp,
            acc_sp,
        }
    }

    /// The states at the start: I = 0, v_f = Ṗ(0) (no derivative kick).
    pub fn initial(k: &Kinematics) -> [f64; STATES] {
        let v = k.velocity;
        [0.0, 0.0, 0.0, v.x, v.y, v.z]
    }

    /// Thrust acceleration U = thrust · T_max / m of the cascade (T_max the nominal
    /// model's total thrust), with its states `st`.
    pub fn control_in(
        &self,
        model: &NominalModel,
        k: &Kinematics,
        d: &RefPoint,
        st: &mut LawState<'_>,
    ) -> Vec3 {
        let out = self.step(k, d, model.gravity, self.hover(model), st);
        out.thrust * (model.thrust_range.1 / model.mass)
    }
}

impl PositionControl for Px4Position {
    /// e = P − ξ^d, ė, and s = ė + K_p∘e (−s is PX4's velocity error before its limits).
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface {
        let e = k.position - d.p;
        let e_dot = k.velocity - d.v;
        Surface {
            e,
            e_dot,
            s: e_dot + self.pos_gain().component_mul(&e),
        }
    }

    /// The cascade at its initial states (I = 0, no derivative term); the world runs it
    /// with its states ([`PositionControl::control_with`]).
    fn control(
        &self,
        model: &NominalModel,
        _s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        _f_hat: &Vec3,
    ) -> Vec3 {
        let z = Self::initial(k);
        let mut z_dot = [0.0; STATES];
        let mut st = LawState {
            z: &z,
            z_dot: &mut z_dot,
            dt: 1.0,
        };
        self.control_in(model, k, d, &mut st)
    }

    fn control_with(
        &self,
        model: &NominalModel,
        _s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        _f_hat: &Vec3,
        st: &mut LawState<'_>,
    ) -> Vec3 {
        self.control_in(model, k, d, st)
    }

    /// No bound: the z loop's 2 % settling estimate 4/(ζω_n) = 8/K_v,z of the
    /// second-order loop K_p, K_v (docs/model.md §10.13); xy is slower: 8/K_v,xy.
    fn settling_bound(&self) -> f64 {
        8.0 / self.xy_vel_p_acc.min(self.z_vel_p_acc)
    }

    fn states(&self) -> usize {
        STATES
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constrain_xy_keeps_the_position_term_first() {
        assert_eq!(constrain_xy([1.0, 0.0], [0.0, 1.0], 5.0), [1.0, 1.0]);
        // v0 alone too long: scaled, v1 dropped
        assert_eq!(constrain_xy([20.0, 0.0], [0.0, 5.0], 10.0), [10.0, 0.0]);
        // part of v1: |[6, 8 s]| = 10 → s = 1
        let v = constrain_xy([6.0, 0.0], [0.0, 16.0], 10.0);
        assert!(
            (v[0] - 6.0).abs() < 1e-12 && (v[1] - 8.0).abs() < 1e-12,
            "{v:?}"
        );
    }

    /// Anti-windup, by hand: a vehicle held at the origin (it cannot move) ordered to
    /// (10, 0, 10) m for 2 s with px4-quadx's T_h = m g/T_max = 0.4905. Then v_sp =
    /// (9.5, 0, 3) m/s, a_sp = (17.1 + I_x, 0, 12) m/s²: tilt capped at 45°, collective
    /// 1.54 > `thr_max`, so the thrust sits on its cap: vertical first, z = √(1 − 0.3²),
    /// horizontal 0.3 → a_lim = 0.3 g/T_h = 6 m/s². Vertical: e_v,z is zeroed, I_z stays 0
    /// (without it 2·3·2 s = 12, clamped at g). Horizontal tracking: İ_x = K_i(e_v −
    /// (2/K_v)(a_sp − a_lim)) = −0.4(2.833 + 1.111 I_x), so I_x tends to I_eq = −2.55 and
    /// is I_eq(1 − e^(−0.444 t)) = −1.50 at 2 s (without it +0.4·9.5·2 s = +7.6).
    #[test]
    fn with_the_thrust_on_its_cap_for_2_s_the_integrator_stays_bounded() {
        let p = Px4Position::default();
        let (g, h, dt) = (9.81, 0.4905, 1e-3);
        let k = Kinematics::at_rest(Vec3::zeros());
        let d = RefPoint {
            p: Vec3::new(10.0, 0.0, 10.0),
            v: Vec3::zeros(),
            a: Vec3::zeros(),
        };
        let mut z = Px4Position::initial(&k);
        let i_eq = 0.3 * g / h - 1.8 * 9.5 / 2.0;
        for _ in 0..2000 {
            let mut z_dot = [0.0; STATES];
            let out = p.step(
                &k,
                &d,
                g,
                h,
                &mut LawState {
                    z: &z,
                    z_dot: &mut z_dot,
                    dt,
                },
            );
            assert!((out.thrust.norm() - 1.0).abs() < 1e-12, "{out:?}");
            for (zi, r) in z.iter_mut().zip(z_dot) {
                *zi += r * dt;
            }
            assert_eq!(z[2], 0.0);
            assert!(z[0] <= 0.0 && z[0] > i_eq, "{z:?}");
        }
        let expected = i_eq * (1.0 - (-0.4 * 2.0 / 1.8 * 2.0f64).exp());
        assert!(
            (z[0] - expected).abs() < 0.01 * expected.abs(),
            "{} vs {expected}",
            z[0]
        );
    }

    #[test]
    fn the_tilt_and_the_thrust_stay_inside_px4_limits() {
        let p = Px4Position::default();
        let (g, h) = (9.81, 0.5);
        // hover: thrust straight up at T_h
        let t = p.thrust_of(&Vec3::zeros(), g, h);
        assert!((t - Vec3::new(0.0, 0.0, 0.5)).norm() < 1e-15);
        // a huge sideways demand: tilt capped at 45°
        let t = p.thrust_of(&Vec3::new(100.0, 0.0, 0.0), g, h);
        assert!((t.x.atan2(t.z).to_degrees() - 45.0).abs() < 1e-9, "{t:?}");
        // a dive: the collective floor thr_min
        let t = p.thrust_of(&Vec3::new(0.0, 0.0, -50.0), g, h);
        assert!((t.z - 0.12).abs() < 1e-15);
        assert!((limit_tilt(&Vec3::new(0.0, 0.0, -1.0), 0.5).z - 0.5f64.cos()).abs() < 1e-12);
    }
}
