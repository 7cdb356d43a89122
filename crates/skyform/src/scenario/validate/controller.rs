//! The controller section's checks: the position and attitude laws' gains, the command
//! filter, the guard, the estimator and the governor.

use super::{Checker, B};
use crate::control::{AttitudeLaw, PositionLaw};
use crate::estimator::rbf::MAX_NODES;
use crate::scenario::{EstimatorFile, ScenarioFile};

/// The predefined-time gains shared by PTSMC and the skyform design: two T_c (s), four
/// α/β (> 0), two η ∈ (0, 1), each named (name, value) under `pre`.
fn check_predefined(
    c: &mut Checker,
    pre: &str,
    tc: [(&str, f64); 2],
    ab: [(&str, f64); 4],
    eta: [(&str, f64); 2],
) {
    for (n, v) in tc {
        c.positive(&format!("{pre}.{n}"), v, "s");
    }
    for (n, v) in ab {
        c.positive(&format!("{pre}.{n}"), v, "");
    }
    for (n, v) in eta {
        c.eta(&format!("{pre}.{n}"), v);
    }
}

/// The skyform design's position law (docs/flight.md).
fn check_skyform_position(c: &mut Checker, p: &crate::control::SkyformPosition) {
    let pre = "controller.position";
    check_predefined(
        c,
        pre,
        [("tc1", p.tc1), ("tc2", p.tc2)],
        [
            ("alpha1", p.alpha1),
            ("beta1", p.beta1),
            ("alpha2", p.alpha2),
            ("beta2", p.beta2),
        ],
        [("eta1", p.eta1), ("eta2", p.eta2)],
    );
    c.non_negative(&format!("{pre}.linear_e"), p.linear_e, "m");
    c.non_negative(&format!("{pre}.linear_s"), p.linear_s, "m/s");
    c.non_negative(&format!("{pre}.epsilon"), p.epsilon, "m/s^2");
    c.positive(&format!("{pre}.boundary_layer"), p.boundary_layer, "m/s");
    c.range(
        &format!("{pre}.max_tilt_deg"),
        p.max_tilt_deg,
        B::Open(0.0),
        B::Open(90.0),
        "deg",
    );
    c.range(
        &format!("{pre}.thrust_share"),
        p.thrust_share,
        B::Open(0.0),
        B::Closed(1.0),
        "",
    );
    c.positive(&format!("{pre}.min_accel"), p.min_accel, "m/s^2");
}

/// The skyform design's attitude law (docs/flight.md).
fn check_skyform_attitude(c: &mut Checker, p: &crate::control::SkyformAttitude) {
    let pre = "controller.attitude";
    check_predefined(
        c,
        pre,
        [("tc3", p.tc3), ("tc4", p.tc4)],
        [
            ("alpha3", p.alpha3),
            ("beta3", p.beta3),
            ("alpha4", p.alpha4),
            ("beta4", p.beta4),
        ],
        [("eta3", p.eta3), ("eta4", p.eta4)],
    );
    c.non_negative(&format!("{pre}.linear_e"), p.linear_e, "rad");
    c.non_negative(&format!("{pre}.linear_s"), p.linear_s, "rad/s");
}

pub(super) fn check_controller(c: &mut Checker, f: &ScenarioFile) {
    let k = &f.controller;
    match &k.position {
        PositionLaw::Ptsmc(p) => {
            let pre = "controller.position";
            check_predefined(
                c,
                pre,
                [("tc1", p.tc1), ("tc2", p.tc2)],
                [
                    ("alpha1", p.alpha1),
                    ("beta1", p.beta1),
                    ("alpha2", p.alpha2),
                    ("beta2", p.beta2),
                ],
                [("eta1", p.eta1), ("eta2", p.eta2)],
            );
            c.non_negative(&format!("{pre}.epsilon_n"), p.epsilon_n, "m/s^2");
            if let Some(d) = p.boundary_layer {
                c.positive(&format!("{pre}.boundary_layer"), d, "m/s");
            }
            c.range(
                &format!("{pre}.eps_sing"),
                p.eps_sing,
                B::Open(0.0),
                B::Closed(1.0),
                "m",
            );
        }
        PositionLaw::Ftsmc(p) => check_ftsmc(c, "controller.position", &p.gains()),
        PositionLaw::Skyform(p) => check_skyform_position(c, p),
        PositionLaw::Px4(p) => super::px4::check_position(c, p, &f.vehicle, f.simulation.dt),
        PositionLaw::Se3(p) => {
            for k in 0..3 {
                c.positive(&format!("controller.position.kp[{k}]"), p.kp[k], "1/s^2");
                c.positive(&format!("controller.position.kd[{k}]"), p.kd[k], "1/s");
                c.non_negative(&format!("controller.position.ki[{k}]"), p.ki[k], "1/s^3");
            }
            c.positive("controller.position.i_limit", p.i_limit, "m/s^2");
        }
    }
    match &k.attitude {
        AttitudeLaw::Ptsmc(p) => {
            let pre = "controller.attitude";
            check_predefined(
                c,
                pre,
                [("tc3", p.tc3), ("tc4", p.tc4)],
                [
                    ("alpha3", p.alpha3),
                    ("beta3", p.beta3),
                    ("alpha4", p.alpha4),
                    ("beta4", p.beta4),
                ],
                [("eta3", p.eta3), ("eta4", p.eta4)],
            );
            c.range(
                &format!("{pre}.eps_sing"),
                p.eps_sing,
                B::Open(0.0),
                B::Closed(1.0),
                "rad",
            );
        }
        AttitudeLaw::Ftsmc(p) => check_ftsmc(c, "controller.attitude", &p.gains()),
        AttitudeLaw::Skyform(p) => check_skyform_attitude(c, p),
        AttitudeLaw::Px4(p) => super::px4::check_attitude(c, p, &f.vehicle, f.simulation.dt),
        AttitudeLaw::Se3(p) => {
            c.positive("controller.attitude.kp_att", p.kp_att, "1/s^2");
            c.positive("controller.attitude.kd_att", p.kd_att, "1/s");
        }
    }
    if let Some(g) = &k.governor {
        c.positive("controller.governor.time", g.time, "s");
        if let Some(a) = g.accel {
            c.positive("controller.governor.accel", a, "m/s^2");
        }
    }
    c.positive("controller.guard.uz_min", k.guard.uz_min, "m/s^2");
    if let Some(t) = k.guard.max_tilt_deg {
        c.range(
            "controller.guard.max_tilt_deg",
            t,
            B::Open(0.0),
            B::Open(90.0),
            "deg",
        );
    }
    if let Some(t) = k.guard.max_thrust {
        c.positive("controller.guard.max_thrust", t, "N");
    }
    let dt = f.simulation.dt;
    if dt.is_finite() && dt > 0.0 {
        c.range(
            "controller.filter.omega",
            k.filter.omega,
            B::Open(0.0),
            B::Closed(1.0 / dt),
            "rad/s",
        );
    }
    c.finite("controller.yaw_deg", k.yaw_deg, "deg");
    if let Some(EstimatorFile::Rbf(r)) = &k.estimator {
        let pre = "controller.estimator";
        let law = match k.position {
            PositionLaw::Ftsmc(_) => Some("ftsmc"),
            PositionLaw::Se3(_) => Some("se3"),
            PositionLaw::Px4(_) => Some("px4"),
            _ => None,
        };
        if let (Some(law), true) = (law, r.c_w.is_none() || r.leakage.is_none()) {
            c.push(
                pre,
                format!(
                    "under controller.position.kind = \"{law}\" the weight law (eq 35) has no \
                     PTSMC gains (T_c2, α₂, β₂, η₂) to derive c_w and the leakage from: set \
                     controller.estimator.c_w and controller.estimator.leakage"
                ),
            );
        }
        let limited = matches!(k.position, PositionLaw::Skyform(p) if p.limit);
        if r.anti_windup && !limited {
            c.push(
                &format!("{pre}.anti_windup"),
                "= true needs a limited command to hold the learning against: set \
                 controller.position.kind = \"skyform\" with limit = true"
                    .to_string(),
            );
        }
        let m = r.inputs.len();
        if m == 0 || m > 3 {
            c.push(
                &format!("{pre}.inputs"),
                format!("has {m} entries; allowed 1 to 3 of \"ez\", \"ez_dot\", \"sz\""),
            );
        }
        for i in 0..m {
            if r.inputs[..i].contains(&r.inputs[i]) {
                c.push(
                    &format!("{pre}.inputs[{i}]"),
                    format!(
                        "= {:?} is repeated; each input may appear once",
                        r.inputs[i]
                    ),
                );
            }
        }
        if r.centers.len() != m {
            c.push(
                &format!("{pre}.centers"),
                format!(
                    "has {} rows but there are {m} inputs; it must be inputs x nodes",
                    r.centers.len()
                ),
            );
        }
        let n = r.nodes();
        if n == 0 || n > MAX_NODES {
            c.push(
                &format!("{pre}.centers[0]"),
                format!("has {n} nodes; allowed 1 to {MAX_NODES}"),
            );
        }
        for (i, row) in r.centers.iter().enumerate() {
            if row.len() != n {
                c.push(
                    &format!("{pre}.centers[{i}]"),
                    format!(
                        "has {} entries but row 0 has {n}; every row must have one entry per node",
                        row.len()
                    ),
                );
            }
            for (j, x) in row.iter().enumerate() {
                c.finite(&format!("{pre}.centers[{i}][{j}]"), *x, "");
            }
        }
        c.positive(&format!("{pre}.width"), r.width, "");
        c.non_negative(&format!("{pre}.learning_rate"), r.learning_rate, "");
        if let Some(x) = r.c_w {
            c.non_negative(&format!("{pre}.c_w"), x, "");
        }
        if let Some(x) = r.leakage {
            c.non_negative(&format!("{pre}.leakage"), x, "1/s");
        }
    }
}

fn check_ftsmc(c: &mut Checker, pre: &str, g: &crate::control::ftsmc::FtsmcGains) {
    for (n, v) in [("k1", g.k1), ("k2", g.k2), ("k3", g.k3), ("k4", g.k4)] {
        c.positive(&format!("{pre}.{n}"), v, "");
    }
    c.range(&format!("{pre}.a"), g.a, B::Open(0.0), B::Open(1.0), "");
    c.range(&format!("{pre}.p"), g.p, B::Open(0.0), B::Open(1.0), "");
    c.range(&format!("{pre}.b"), g.b, B::Open(1.0), B::Closed(10.0), "");
    c.range(&format!("{pre}.q"), g.q, B::Open(1.0), B::Closed(10.0), "");
    c.range(
        &format!("{pre}.eps_sing"),
        g.eps_sing,
        B::Open(0.0),
        B::Closed(1.0),
        "",
    );
    if let Some(l) = g.derivative_limit {
        c.positive(&format!("{pre}.derivative_limit"), l, "");
    }
}
