//! Beyond the paper: the geometric SE(3) tracking controller of Lee, Leok & McClamroch
//! (2010) as RotorPy 3.0.0's `SE3Control` implements it (docs/model.md §10.4,
//! `controllers/quadrotor_control.py:124-162`), the baseline that RotorPy, crazyflow and
//! PX4 users know.
//!
//! Position (`controller.position.kind = "se3"`): F_des/m = −K_p e_x − K_d e_v + ẍ_d + g e3,
//! and optionally (ours, not RotorPy's) − K_i∘∫e_x with the integral held within
//! |K_i∘∫e_x| ≤ `i_limit` per axis (docs/model.md §10.4).
//! Attitude (`controller.attitude.kind = "se3"`): R_d from b3d = F_des/‖F_des‖ and the
//! heading c1d = [cos ψ_d, sin ψ_d, 0], e_R = ½ vee(R_dᵀR − RᵀR_d), e_ω = ω − [0, 0, ψ̇_d],
//! u1 = F_des·(R e3), u2 = J(−kp_att e_R − kd_att e_ω) + ω × Jω. RotorPy's simplifications
//! are kept (no R ᵀR_d Ω_d term, no feedforward of jerk/snap, no saturation handling).
//!
//! skyform's plants take an Euler-angle acceleration τ and form the body torque as
//! τ_b = J(W τ + Ẇ Ȧ) + ω × Jω with the nominal J; [`Se3Attitude::command`] returns
//! τ = W⁻¹(ω̇_d − Ẇ Ȧ) with ω̇_d = −kp_att e_R − kd_att e_ω, so the body torque is exactly
//! RotorPy's u2 (J cancels).

use super::{LawState, PositionControl, Surface};
use crate::math::Vec3;
use crate::plant::rigid::{euler_to_body, euler_to_body_rate};
use crate::plant::{Kinematics, NominalModel};
use crate::reference::RefPoint;
use nalgebra::{Matrix3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// SE(3) position gains (RotorPy's defaults, `quadrotor_control.py:59-60`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Se3Position {
    /// K_p per axis (s⁻²). RotorPy: [6.5, 6.5, 15].
    pub kp: [f64; 3],
    /// K_d per axis (s⁻¹). RotorPy: [4, 4, 9].
    pub kd: [f64; 3],
    /// K_i per axis (s⁻³), ours: integral action on the position error. Default 0 (none,
    /// RotorPy's law; the law then has no state).
    #[serde(skip_serializing_if = "is_zero")]
    pub ki: [f64; 3],
    /// Limit of the integral term |K_i∘∫e| per axis (m/s²): the integral stops growing
    /// there (clamping anti-windup). Default 2.
    #[serde(skip_serializing_if = "is_default_limit")]
    pub i_limit: f64,
}

fn is_zero(k: &[f64; 3]) -> bool {
    k.iter().all(|x| *x == 0.0)
}

fn is_default_limit(l: &f64) -> bool {
    *l == DEFAULT_I_LIMIT
}

const DEFAULT_I_LIMIT: f64 = 2.0;

impl Default for Se3Position {
    fn default() -> Self {
        Self {
            kp: [6.5, 6.5, 15.0],
            kd: [4.0, 4.0, 9.0],
            ki: [0.0; 3],
            i_limit: DEFAULT_I_LIMIT,
        }
    }
}

impl Se3Position {
    /// The integral's rate over one step: İ = e, except where |K_i I| would pass
    /// `i_limit`, where the integral is held at the limit.
    fn integrate(&self, e: &Vec3, st: &mut LawState<'_>) -> Vec3 {
        let mut term = Vec3::zeros();
        for i in 0..3 {
            let ki = self.ki[i];
            let next = st.z[i] + e[i] * st.dt;
            let cap = self.i_limit / ki;
            st.reach(i, next.clamp(-cap, cap));
            term[i] = ki * st.z[i];
        }
        term
    }
}

impl PositionControl for Se3Position {
    fn surface(&self, k: &Kinematics, d: &RefPoint) -> Surface {
        let e = k.position - d.p;
        let e_dot = k.velocity - d.v;
        Surface {
            e,
            e_dot,
            s: e_dot
                + Vec3::from(self.kp)
                    .component_mul(&e)
                    .component_div(&Vec3::from(self.kd)),
        }
    }

    fn control(
        &self,
        model: &NominalModel,
        s: &Surface,
        _k: &Kinematics,
        d: &RefPoint,
        _f_hat: &Vec3,
    ) -> Vec3 {
        // F_des/m (docs/model.md §10.4, :126-129)
        -Vec3::from(self.kp).component_mul(&s.e) - Vec3::from(self.kd).component_mul(&s.e_dot)
            + d.a
            + model.gravity_vector()
    }

    /// No predefined bound: the linear 2 % settling estimate 4/(ζ ω_n) = 8/K_d of the
    /// slowest axis.
    fn settling_bound(&self) -> f64 {
        8.0 / self.kd.iter().fold(f64::INFINITY, |m, k| m.min(*k))
    }

    /// The integral ∫e per axis when `ki` is set; none otherwise.
    fn states(&self) -> usize {
        if is_zero(&self.ki) {
            0
        } else {
            3
        }
    }

    fn control_with(
        &self,
        model: &NominalModel,
        s: &Surface,
        k: &Kinematics,
        d: &RefPoint,
        f_hat: &Vec3,
        st: &mut LawState<'_>,
    ) -> Vec3 {
        let u = self.control(model, s, k, d, f_hat);
        if st.z.is_empty() {
            return u;
        }
        u - self.integrate(&s.e, st)
    }
}

/// SE(3) attitude gains (RotorPy's `kp_att`, `kd_att`; per airframe in
/// [`crate::plant::Preset::attitude_gains`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Se3Attitude {
    /// kp_att (s⁻²). RotorPy default 310 (hummingbird 544).
    pub kp_att: f64,
    /// kd_att (s⁻¹). RotorPy default 57 (hummingbird 46.64).
    pub kd_att: f64,
}

impl Default for Se3Attitude {
    fn default() -> Self {
        Self {
            kp_att: 310.0,
            kd_att: 57.0,
        }
    }
}

/// vee of a skew matrix as RotorPy writes it: [−S₁₂, S₀₂, −S₀₁] (:119-121).
fn vee(s: &Matrix3<f64>) -> Vec3 {
    Vec3::new(-s[(1, 2)], s[(0, 2)], -s[(0, 1)])
}

/// What the SE(3) attitude law commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Se3Command {
    /// Collective thrust u1 = F_des·(R e3) (N).
    pub thrust: f64,
    /// Euler-angle acceleration τ that makes the plant's body torque RotorPy's u2.
    pub tau: Vec3,
    /// Attitude error e_R.
    pub e_r: Vec3,
    /// Desired rotation R_d.
    pub r_d: Matrix3<f64>,
}

/// The geometric attitude error of docs/model.md §10.4 in one state: R, R_d, e_R and ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometric {
    /// Body → inertial rotation R.
    pub r: Matrix3<f64>,
    /// Desired rotation R_d = [b1d b2d b3d].
    pub r_d: Matrix3<f64>,
    /// e_R = ½ vee(R_dᵀR − RᵀR_d).
    pub e_r: Vec3,
    /// Body rates ω = W(A) Ȧ.
    pub omega: Vec3,
    /// Collective thrust u1 = F_des·(R e3) (N).
    pub thrust: f64,
}

impl Geometric {
    /// R_d from b3d = F_des/‖F_des‖ (F_des = m u) and c1d = [cos ψ_d, sin ψ_d, 0]
    /// (:137-146); `None` if F_des = 0 or F_des ∥ c1d.
    pub fn new(k: &Kinematics, u: &Vec3, yaw_d: f64, mass: f64) -> Option<Self> {
        let a = k.attitude;
        let r = *UnitQuaternion::from_euler_angles(a.x, a.y, a.z)
            .to_rotation_matrix()
            .matrix();
        let f_des = u * mass;
        let b3d = f_des.try_normalize(0.0)?;
        let c1d = Vec3::new(yaw_d.cos(), yaw_d.sin(), 0.0);
        let b2d = b3d.cross(&c1d).try_normalize(0.0)?;
        let b1d = b2d.cross(&b3d);
        let r_d = Matrix3::from_columns(&[b1d, b2d, b3d]);
        Some(Self {
            r,
            r_d,
            e_r: 0.5 * vee(&(r_d.transpose() * r - r.transpose() * r_d)),
            omega: euler_to_body(&a) * k.attitude_rate,
            thrust: f_des.dot(&r.column(2)),
        })
    }

    /// The Euler-angle acceleration τ = W⁻¹(ω̇_d − Ẇ Ȧ) whose body torque through the
    /// plant's nominal J is J ω̇_d + ω × Jω; `None` at 90° pitch.
    pub fn euler_acceleration(k: &Kinematics, wdot_d: &Vec3) -> Option<Vec3> {
        let a = k.attitude;
        Some(
            euler_to_body(&a).try_inverse()?
                * (wdot_d - euler_to_body_rate(&a, &k.attitude_rate) * k.attitude_rate),
        )
    }
}

impl Se3Attitude {
    /// The command for thrust acceleration `u` (= F_des/m), desired yaw ψ_d and mass m;
    /// `None` if F_des = 0 or F_des ∥ c1d (R_d undefined; RotorPy has no guard).
    pub fn command(&self, k: &Kinematics, u: &Vec3, yaw_d: f64, mass: f64) -> Option<Se3Command> {
        let g = Geometric::new(k, u, yaw_d, mass)?;
        let e_w = g.omega; // ψ̇_d = 0
        let wdot_d = -self.kp_att * g.e_r - self.kd_att * e_w;
        Some(Se3Command {
            thrust: g.thrust,
            tau: Geometric::euler_acceleration(k, &wdot_d)?,
            e_r: g.e_r,
            r_d: g.r_d,
        })
    }
}

impl Se3Attitude {
    /// The attitude loop's linear 2 % estimate 8/kd_att.
    pub fn settling_bound(&self) -> f64 {
        8.0 / self.kd_att
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hover_command_is_weight_and_no_torque() {
        let g = Se3Attitude::default();
        let k = Kinematics::at_rest(Vec3::zeros());
        let c = g.command(&k, &Vec3::new(0.0, 0.0, 9.81), 0.0, 2.0).unwrap();
        assert!((c.thrust - 19.62).abs() < 1e-12 && c.tau.norm() < 1e-15);
        // a tilted request: e_R about −x for thrust toward +y (τx > 0 tilts toward −y)
        let c = g.command(&k, &Vec3::new(0.0, 1.0, 9.81), 0.0, 1.0).unwrap();
        assert!(c.e_r.x > 0.0 && c.tau.x < 0.0, "{:?}", c.e_r);
        assert!((c.thrust - 9.81).abs() < 1e-12);
    }
}
