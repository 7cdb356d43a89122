//! PX4's attitude loop (`mc_att_control/AttitudeControl/AttitudeControl.cpp`,
//! `ControlMath::thrustToAttitude`; docs/model.md §10.13) and the cascade's attitude side
//! (`controller.attitude.kind = "px4"`: attitude P → [`super::rate`] → torque).
//!
//! q_d from the thrust direction and ψ_d; q_d,red = (rotation taking the current thrust
//! axis to the desired one) · q, the tilt alone; the yaw left, q_d,red⁻¹ q_d =
//! (cos α/2, 0, 0, sin α/2), is cut to α·`yaw_weight`; q_e = q⁻¹ q_d and
//! ω_sp = K∘2 vec(q_e) (sign of q_e,w ≥ 0) with K_yaw = `yaw_p`/`yaw_weight`, each axis
//! within ±`rate_max`.

use super::rate::{self, RateGains};
use super::Airframe;
use crate::control::se3::Geometric;
use crate::control::LawState;
use crate::math::Vec3;
use crate::plant::rigid::euler_to_body;
use crate::plant::Kinematics;
use nalgebra::{Matrix3, Quaternion, Rotation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

/// PX4's attitude and rate gains (`controller.attitude.kind = "px4"`); defaults are PX4's
/// (`mc_att_control_params.yaml`, `mc_rate_control_params.yaml`,
/// `imu_gyro_parameters.yaml`). Arrays are [roll, pitch, yaw].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Px4Attitude {
    /// MC_ROLL_P, MC_PITCH_P, MC_YAW_P (1/s). PX4: 4, 4, 2.8.
    pub att_p: [f64; 3],
    /// MC_YAW_WEIGHT ([0, 1]). PX4: 0.4.
    pub yaw_weight: f64,
    /// MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX (deg/s). PX4: 220, 220, 200.
    pub rate_max: [f64; 3],
    /// MC_ROLLRATE_P, MC_PITCHRATE_P, MC_YAWRATE_P (normalised torque per rad/s).
    /// PX4: 0.15, 0.15, 0.2.
    pub rate_p: [f64; 3],
    /// MC_ROLLRATE_I, MC_PITCHRATE_I, MC_YAWRATE_I (per rad). PX4: 0.2, 0.2, 0.1.
    pub rate_i: [f64; 3],
    /// MC_ROLLRATE_D, MC_PITCHRATE_D, MC_YAWRATE_D (per rad/s²). PX4: 0.003, 0.003, 0.
    pub rate_d: [f64; 3],
    /// MC_RR_INT_LIM, MC_PR_INT_LIM, MC_YR_INT_LIM (normalised torque). PX4: 0.3 each.
    pub rate_int_lim: [f64; 3],
    /// IMU_DGYRO_CUTOFF (Hz): low-pass on the angular acceleration of the D term. PX4: 20.
    pub dgyro_cutoff: f64,
}

impl Default for Px4Attitude {
    fn default() -> Self {
        Self {
            att_p: [4.0, 4.0, 2.8],
            yaw_weight: 0.4,
            rate_max: [220.0, 220.0, 200.0],
            rate_p: [0.15, 0.15, 0.2],
            rate_i: [0.2, 0.2, 0.1],
            rate_d: [0.003, 0.003, 0.0],
            rate_int_lim: [0.3, 0.3, 0.3],
            dgyro_cutoff: 20.0,
        }
    }
}

/// Number of states of the attitude side: the rate integral, then the low-passed rate.
pub const STATES: usize = rate::STATES;

/// What the PX4 attitude side commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Px4Command {
    /// Collective thrust ‖thrust‖ · 4f_max (N).
    pub thrust: f64,
    /// Euler-angle acceleration whose body torque (docs/model.md §2.6) is the rate loop's.
    pub tau: Vec3,
    /// Attitude error 2 vec(q_e) (rad, body).
    pub e_q: Vec3,
    /// Normalised torque of the rate loop.
    pub torque: Vec3,
}

/// ControlMath::bodyzToAttitude: the rotation whose z axis is `body_z` (unit) and whose
/// x axis lies in the vertical plane of heading ψ.
pub fn body_z_to_attitude(body_z: &Vec3, yaw: f64) -> Matrix3<f64> {
    let y_c = Vec3::new(-yaw.sin(), yaw.cos(), 0.0);
    let mut body_x = y_c.cross(body_z);
    if body_z.z < 0.0 {
        body_x = -body_x;
    }
    if body_z.z.abs() < 1e-6 {
        body_x = Vec3::new(0.0, 0.0, 1.0);
    }
    let body_x = body_x.normalize();
    let body_y = body_z.cross(&body_x);
    Matrix3::from_columns(&[body_x, body_y, *body_z])
}

fn canonical(q: Quaternion<f64>) -> Quaternion<f64> {
    if q.w < 0.0 {
        -q
    } else {
        q
    }
}

impl Px4Attitude {
    /// The P gains after PX4's `setProportionalGain` (yaw divided by the yaw weight).
    fn gain(&self) -> Vec3 {
        let mut k = Vec3::from(self.att_p);
        let w = self.yaw_weight.clamp(0.0, 1.0);
        if w > 1e-4 {
            k.z /= w;
        }
        k
    }

    /// AttitudeControl::update: the body-rate setpoint (rad/s) and the error 2 vec(q_e)
    /// for attitude q and desired attitude q_d.
    pub fn rate_setpoint(&self, q: &UnitQuaternion<f64>, qd: &UnitQuaternion<f64>) -> (Vec3, Vec3) {
        let e_z = q * Vec3::z();
        let e_z_d = qd * Vec3::z();
        let qd_red = match UnitQuaternion::rotation_between(&e_z, &e_z_d) {
            Some(r) if r.i.abs() <= 1.0 - 1e-5 && r.j.abs() <= 1.0 - 1e-5 => r * q,
            _ => *qd,
        };
        let mut dyaw = canonical((qd_red.inverse() * qd).into_inner());
        dyaw.w = dyaw.w.clamp(-1.0, 1.0);
        dyaw.k = dyaw.k.clamp(-1.0, 1.0);
        let w = self.yaw_weight.clamp(0.0, 1.0);
        let scaled = Quaternion::new(
            (w * dyaw.w.acos()).cos(),
            0.0,
            0.0,
            (w * dyaw.k.asin()).sin(),
        );
        let qd = qd_red.into_inner() * scaled;
        let qe = canonical(q.inverse().into_inner() * qd);
        let e_q = qe.imag() * 2.0;
        let lim = Vec3::from(self.rate_max.map(f64::to_radians));
        let rate_sp = self
            .gain()
            .component_mul(&e_q)
            .zip_map(&lim, |r, l| r.clamp(-l, l));
        (rate_sp, e_q)
    }

    fn rate_gains(&self) -> RateGains {
        RateGains {
            p: Vec3::from(self.rate_p),
            i: Vec3::from(self.rate_i),
            d: Vec3::from(self.rate_d),
            int_lim: Vec3::from(self.rate_int_lim),
            d_cutoff: self.dgyro_cutoff,
        }
    }

    /// The command for thrust acceleration `u` (= thrust vector · 4f_max/m), ψ_d and mass
    /// m on `airframe`, with the rate loop's states `st`. `None` if `u` = 0 or at 90°
    /// pitch.
    pub fn command(
        &self,
        k: &Kinematics,
        u: &Vec3,
        yaw_d: f64,
        mass: f64,
        airframe: &Airframe,
        st: &mut LawState<'_>,
    ) -> Option<Px4Command> {
        let thrust_vec = u * mass;
        let body_z = thrust_vec.try_normalize(0.0)?;
        let a = k.attitude;
        let q = UnitQuaternion::from_euler_angles(a.x, a.y, a.z);
        let r_d = body_z_to_attitude(&body_z, yaw_d);
        let qd = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r_d));
        let (rate_sp, e_q) = self.rate_setpoint(&q, &qd);
        let omega = euler_to_body(&a) * k.attitude_rate;
        let torque = rate::update(&self.rate_gains(), &omega, &rate_sp, st);
        // physical torque, then the Euler-angle acceleration the plant turns into it
        let m = torque.component_mul(&airframe.torque_max);
        let j = airframe.inertia;
        let wdot = (m - omega.cross(&j.component_mul(&omega))).component_div(&j);
        Some(Px4Command {
            thrust: thrust_vec.norm(),
            tau: Geometric::euler_acceleration(k, &wdot)?,
            e_q,
            torque,
        })
    }

    /// No bound: the attitude loop's first-order 2 % estimate 4/K_roll.
    pub fn settling_bound(&self) -> f64 {
        4.0 / self.att_p[0].min(self.att_p[1])
    }

    /// The states at the start: no rate integral, the filter at the body rate.
    pub fn initial(k: &Kinematics) -> [f64; STATES] {
        let w = euler_to_body(&k.attitude) * k.attitude_rate;
        [0.0, 0.0, 0.0, w.x, w.y, w.z]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pure_tilt_error_asks_for_the_roll_rate_that_undoes_it() {
        let a = Px4Attitude::default();
        let q = UnitQuaternion::from_euler_angles(0.1, 0.0, 0.0);
        let (w, e) = a.rate_setpoint(&q, &UnitQuaternion::identity());
        // 2 sin(−0.05) about x, times MC_ROLL_P = 4
        assert!((e.x - 2.0 * (-0.05f64).sin()).abs() < 1e-12, "{e:?}");
        assert!((w.x - 4.0 * e.x).abs() < 1e-12 && w.y.abs() < 1e-12 && w.z.abs() < 1e-12);
    }

    #[test]
    fn yaw_is_weighted_and_its_gain_compensated() {
        let a = Px4Attitude::default();
        // a yaw error of 0.2 rad alone: α·w = 0.08 rad kept, gain 2.8/0.4 = 7
        let qd = UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2);
        let (w, e) = a.rate_setpoint(&UnitQuaternion::identity(), &qd);
        assert!((e.z - 2.0 * 0.04f64.sin()).abs() < 1e-12, "{e:?}");
        assert!((w.z - 7.0 * e.z).abs() < 1e-12);
        // a large roll error is capped at MC_ROLLRATE_MAX
        let (w, _) = a.rate_setpoint(
            &UnitQuaternion::identity(),
            &UnitQuaternion::from_euler_angles(1.2, 0.0, 0.0),
        );
        assert!((w.x - 220f64.to_radians()).abs() < 1e-12, "{w:?}");
    }

    #[test]
    fn the_desired_frame_has_the_thrust_axis_and_the_heading() {
        let b = Vec3::new(0.3, -0.2, 1.0).normalize();
        let r = body_z_to_attitude(&b, 0.7);
        assert!((r.column(2) - b).norm() < 1e-15);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        // level thrust: the frame is the heading's
        let r = body_z_to_attitude(&Vec3::z(), 0.7);
        assert!((r.column(0) - Vec3::new(0.7f64.cos(), 0.7f64.sin(), 0.0)).norm() < 1e-15);
    }
}
