//! The checks of PX4's cascade (`kind = "px4"`, docs/model.md §10.13): the gains and
//! limits within PX4's own meaning, and an airframe with rotor limits to normalise by.

use super::{Checker, B};
use crate::control::{Px4Attitude, Px4Position};
use crate::plant::{PlantModel, VehicleParams};

/// The cascade normalises thrust and torque by the rotors' limits: the rotor-speed model.
fn check_airframe(c: &mut Checker, pre: &str, v: &VehicleParams) {
    if v.model != PlantModel::RotorSpeed {
        c.push(
            &format!("{pre}.kind"),
            format!(
                "= \"px4\" normalises thrust and torque by the rotors' limits: it needs \
                 vehicle.model = \"rotor-speed\" (a vehicle.preset), not {:?}",
                v.model
            ),
        );
    }
}

pub(super) fn check_position(c: &mut Checker, p: &Px4Position, v: &VehicleParams, dt: f64) {
    let pre = "controller.position";
    check_airframe(c, pre, v);
    for (n, x, unit) in [
        ("xy_p", p.xy_p, "1/s"),
        ("z_p", p.z_p, "1/s"),
        ("xy_vel_p_acc", p.xy_vel_p_acc, "1/s"),
        ("z_vel_p_acc", p.z_vel_p_acc, "1/s"),
        ("xy_vel_max", p.xy_vel_max, "m/s"),
        ("z_vel_max_up", p.z_vel_max_up, "m/s"),
        ("z_vel_max_dn", p.z_vel_max_dn, "m/s"),
    ] {
        c.positive(&format!("{pre}.{n}"), x, unit);
    }
    for (n, x, unit) in [
        ("xy_vel_i_acc", p.xy_vel_i_acc, "1/s^2"),
        ("z_vel_i_acc", p.z_vel_i_acc, "1/s^2"),
        ("xy_vel_d_acc", p.xy_vel_d_acc, ""),
        ("z_vel_d_acc", p.z_vel_d_acc, ""),
    ] {
        c.non_negative(&format!("{pre}.{n}"), x, unit);
    }
    c.range(
        &format!("{pre}.tiltmax_air"),
        p.tiltmax_air,
        B::Open(0.0),
        B::Open(90.0),
        "deg",
    );
    c.range(
        &format!("{pre}.thr_max"),
        p.thr_max,
        B::Open(0.0),
        B::Closed(1.0),
        "",
    );
    let top = if p.thr_max.is_finite() {
        p.thr_max
    } else {
        1.0
    };
    c.range(
        &format!("{pre}.thr_min"),
        p.thr_min,
        B::Open(0.0),
        B::Open(top),
        "",
    );
    c.range(
        &format!("{pre}.thr_xy_marg"),
        p.thr_xy_marg,
        B::Closed(0.0),
        B::Closed(top),
        "",
    );
    if let Some(h) = p.thr_hover {
        c.range(
            &format!("{pre}.thr_hover"),
            h,
            B::Open(0.0),
            B::Open(top),
            "",
        );
    }
    // the collective floor must be below hover, or the vehicle cannot hold its height
    let t_max = v.thrust_range().1;
    let hover = p.thr_hover.unwrap_or(v.mass * v.gravity / t_max);
    if v.model == PlantModel::RotorSpeed && hover.is_finite() && p.thr_min >= hover {
        c.push(
            &format!("{pre}.thr_min"),
            format!(
                "= {} is not below the hover thrust {hover:.4} (m g / T_max = {:.4} N / \
                 {t_max:.4} N): the thrust floor would lift the vehicle away; allowed \
                 (0, {hover:.4}) (PX4's MPC_THR_MIN may go down to 0.05)",
                p.thr_min,
                v.mass * v.gravity
            ),
        );
    }
    // the derivative filter's forward-Euler step is stable for 2π f dt < 2
    if dt.is_finite() && dt > 0.0 {
        c.range(
            &format!("{pre}.veld_lp"),
            p.veld_lp,
            B::Open(0.0),
            B::Open(1.0 / (std::f64::consts::PI * dt)),
            "Hz",
        );
    }
}

pub(super) fn check_attitude(c: &mut Checker, p: &Px4Attitude, v: &VehicleParams, dt: f64) {
    let pre = "controller.attitude";
    check_airframe(c, pre, v);
    for k in 0..3 {
        c.non_negative(&format!("{pre}.att_p[{k}]"), p.att_p[k], "1/s");
        c.positive(&format!("{pre}.rate_max[{k}]"), p.rate_max[k], "deg/s");
        c.non_negative(&format!("{pre}.rate_p[{k}]"), p.rate_p[k], "1/(rad/s)");
        c.non_negative(&format!("{pre}.rate_i[{k}]"), p.rate_i[k], "1/rad");
        c.non_negative(&format!("{pre}.rate_d[{k}]"), p.rate_d[k], "1/(rad/s^2)");
        c.non_negative(&format!("{pre}.rate_int_lim[{k}]"), p.rate_int_lim[k], "");
    }
    c.range(
        &format!("{pre}.yaw_weight"),
        p.yaw_weight,
        B::Closed(0.0),
        B::Closed(1.0),
        "",
    );
    if dt.is_finite() && dt > 0.0 {
        c.range(
            &format!("{pre}.dgyro_cutoff"),
            p.dgyro_cutoff,
            B::Open(0.0),
            B::Open(1.0 / (std::f64::consts::PI * dt)),
            "Hz",
        );
    }
}
