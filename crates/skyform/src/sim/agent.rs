//! One agent's step on the scalar kernel: the control chain ([`evaluate_agent`]: plan,
//! position loop with the estimator, thrust and attitude extraction, command filter,
//! attitude loop, checks and the sample) and one RK4 step under zero-order hold
//! ([`advance_agent`]); the batched kernel runs them for the agents outside full blocks,
//! and shares the checks.

use super::{Anchor, Divergence, External, Sample, Scratch, WorldSetup};
use crate::control::{
    extract, AttitudeControl, AttitudeLaw, AttitudeTarget, LawState, PositionControl, PositionLaw,
    MAX_LAW_STATES,
};
use crate::math::Vec3;
use crate::planner::{Neighbours, VfMode};
use crate::plant::{Actuation, Kinematics};
use crate::reference::RefPoint;

/// The commands one agent holds over a step (zero-order hold).
#[derive(Debug, Clone, Copy)]
pub(super) struct Held {
    pub(super) act: Actuation,
    pub(super) attitude_cmd: Vec3,
    pub(super) inter_push: Vec3,
    pub(super) mode: VfMode,
    /// Γ given from outside ([`External::Gamma`]), replacing the planner's.
    pub(super) gamma: Option<Vec3>,
    /// Rates of the laws' own states ([`LawState`]), position law's first.
    pub(super) law_rates: [f64; MAX_LAW_STATES],
    /// The downwash acceleration on the z axis over the step (docs/model.md §17.2),
    /// from the positions at its start; `None` without downwash.
    pub(super) wake: Option<f64>,
    /// What ξ_r is built on over the step (docs/model.md §13.1).
    pub(super) anchor: Anchor,
}

impl Default for Held {
    fn default() -> Self {
        Self {
            act: Actuation::new(0.0, Vec3::zeros()),
            attitude_cmd: Vec3::zeros(),
            inter_push: Vec3::zeros(),
            mode: VfMode::default(),
            gamma: None,
            law_rates: [0.0; MAX_LAW_STATES],
            wake: None,
            anchor: Anchor::Curve,
        }
    }
}

/// Offsets of the parts of one agent's state vector.
#[derive(Debug, Clone, Copy)]
pub(super) struct Layout {
    pub(super) filter: usize,
    pub(super) plan: usize,
    pub(super) weights: usize,
    /// The laws' own states ([`LawState`]): the position law's, then the attitude law's.
    pub(super) ctrl: usize,
    pub(super) dim: usize,
}

pub(super) fn v3(x: &[f64], i: usize) -> Vec3 {
    Vec3::new(x[i], x[i + 1], x[i + 2])
}

pub(super) fn put(x: &mut [f64], i: usize, v: &Vec3) {
    x[i..i + 3].copy_from_slice(v.as_slice());
}

pub(super) fn non_finite(v: &Vec3) -> Option<f64> {
    v.iter().copied().find(|x| !x.is_finite())
}

/// The first non-finite part of the kinematics, named as a divergence reports it.
pub(super) fn check_kinematics(kin: &Kinematics) -> Option<(&'static str, f64)> {
    [
        ("position", kin.position),
        ("velocity", kin.velocity),
        ("attitude", kin.attitude),
        ("attitude rate", kin.attitude_rate),
    ]
    .into_iter()
    .find_map(|(name, v)| non_finite(&v).map(|bad| (name, bad)))
}

/// The first non-finite part of the planned state ξ_d.
pub(super) fn check_desired(desired: &RefPoint) -> Option<(&'static str, f64)> {
    [
        ("planned position", desired.p),
        ("planned acceleration", desired.a),
    ]
    .into_iter()
    .find_map(|(name, v)| non_finite(&v).map(|bad| (name, bad)))
}

/// The first divergence bound the agent is beyond (tracking error, speed, tilt).
pub(super) fn check_limits(
    limits: &super::Limits,
    e: &Vec3,
    kin: &Kinematics,
) -> Option<(&'static str, f64)> {
    let err = e.norm();
    if err > limits.max_error {
        return Some(("tracking error norm(P - xi_d) (m)", err));
    }
    let speed = kin.velocity.norm();
    if speed > limits.max_speed {
        return Some(("speed norm(v) (m/s)", speed));
    }
    let tilt = kin.attitude.x.abs().max(kin.attitude.y.abs());
    if tilt > limits.max_tilt_deg.to_radians() {
        return Some(("tilt max(abs(roll), abs(pitch)) (deg)", tilt.to_degrees()));
    }
    None
}

/// The planner's part of one agent's evaluation (eq 15–22): ξ_d, the inter-agent push
/// and the virtual-force mode (ξ_d = ξ_r without a planner).
#[allow(clippy::too_many_arguments)]
pub(super) fn plan_agent(
    setup: &WorldSetup,
    l: Layout,
    nb: &Neighbours<'_>,
    i: usize,
    t: f64,
    x: &[f64],
    reference: &RefPoint,
    external: Option<&External>,
) -> (RefPoint, Vec3, VfMode) {
    let mut inter_push = Vec3::zeros();
    let mut mode = VfMode::default();
    let desired = match &setup.planner {
        None => *reference,
        Some(apf) => {
            let p = v3(x, l.plan);
            let v = v3(x, l.plan + 3);
            (inter_push, mode) = apf.interaction(i, &p, &v, reference, nb, t);
            let a = match external {
                Some(External::Gamma(g)) => *g,
                _ => apf.acceleration(&p, &v, reference, &inter_push, mode, t),
            };
            RefPoint { p, v, a }
        }
    };
    (desired, inter_push, mode)
}

#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_agent(
    setup: &WorldSetup,
    l: Layout,
    nb: &Neighbours<'_>,
    i: usize,
    t: f64,
    x: &[f64],
    held: &mut Held,
    drive: &mut [f64],
    out: &mut Sample,
    external: Option<&External>,
    estimate: Option<&Kinematics>,
) -> Option<Divergence> {
    let diverged = |quantity: &str, value: f64| {
        Some(Divergence {
            t,
            agent: i,
            quantity: quantity.to_string(),
            value,
        })
    };
    let c = &setup.controller;
    let agent = &setup.agents[i];
    let kin = setup.plant.kinematics(&x[..l.filter]);
    if let Some((name, bad)) = check_kinematics(&kin) {
        return diverged(name, bad);
    }
    // what the controllers read: the estimate with sensing, the truth without
    let truth = kin;
    let kin = match estimate {
        Some(k) => {
            if let Some((name, bad)) = check_kinematics(k) {
                return diverged(&format!("estimated {name}"), bad);
            }
            *k
        }
        None => kin,
    };
    let anchor = match (agent.on_received, external) {
        (false, _) | (_, Some(External::Setpoint { .. })) => Anchor::Curve,
        (true, _) => match nb.leader(i) {
            Some((p, v, moving)) => Anchor::Leader { p, v, t, moving },
            None => Anchor::Start,
        },
    };
    let (reference, yaw_d) = match external {
        Some(External::Setpoint { reference, yaw, .. }) => (*reference, *yaw),
        _ => (agent.reference_on(&anchor, t), c.yaw_d),
    };
    let (desired, inter_push, mode) = plan_agent(setup, l, nb, i, t, x, &reference, external);
    // the reference governor without a planner (control::governor)
    let desired = match (&setup.planner, &c.governor) {
        (None, Some(g)) => g.shape(t, &agent.initial, &agent.reference_at(0.0), &desired),
        _ => desired,
    };
    if let Some((name, bad)) = check_desired(&desired) {
        return diverged(name, bad);
    }

    // position loop + estimator (eq 24–35)
    let surface = c.position.surface(&kin, &desired);
    let weights = &x[l.weights..l.ctrl];
    let mut f_hat = Vec3::zeros();
    if let Some(net) = &c.estimator {
        let n = net.nodes();
        let (e, e_dot, s) = (surface.e.into(), surface.e_dot.into(), surface.s.into());
        // one copy per estimated axis: z only in the paper (eq 13-14)
        for (j, &k) in net.axes().iter().enumerate() {
            let input = net.input_of(&e, &e_dot, &s, k);
            let (w, d) = (&weights[j * n..(j + 1) * n], &mut drive[j * n..(j + 1) * n]);
            f_hat[k] = net.estimate_of(&input, surface.s[k], w, d);
        }
    }
    let model = setup.plant.nominal();
    let np = c.position.states();
    let mut law_rates = [0.0; MAX_LAW_STATES];
    let (rates_p, rates_a) = law_rates.split_at_mut(np);
    let u = c.position.control_with(
        &model,
        &surface,
        &kin,
        &desired,
        &f_hat,
        &mut LawState {
            z: &x[l.ctrl..l.ctrl + np],
            z_dot: rates_p,
            dt: setup.dt,
        },
    );
    // conditional integration of the estimator (docs/model.md §10.10)
    if let (Some(net), PositionLaw::Skyform(p)) = (&c.estimator, &c.position) {
        if net.anti_windup() && p.limit {
            let own = p.unlimited(&model, &surface, &kin, &desired, &f_hat);
            net.hold_windup(&(u - own), &surface.s, drive);
        }
    }
    let u = match external {
        Some(External::AddU(d)) => u + d,
        Some(External::SetU(u)) | Some(External::Setpoint { u: Some(u), .. }) => *u,
        _ => u,
    };
    if let Some(bad) = non_finite(&u) {
        return diverged("thrust acceleration U", bad);
    }

    // thrust and desired attitude (eq 11–12), command filter, attitude loop (eq 46–53)
    let cmd = extract(&u, yaw_d, model.mass, &c.guard);
    if cmd.thrust == 0.0 {
        return diverged(
            "thrust command T (U = 0 leaves the attitude undefined)",
            0.0,
        );
    }
    let xf = v3(x, l.filter);
    let vf = v3(x, l.filter + 3);
    let target = AttitudeTarget {
        a: xf,
        a_dot: vf,
        a_ddot: c.filter.accel(&cmd.attitude, &xf, &vf),
    };
    // an Euler-angle loop: τ from the filtered A_d (eq 46–53)
    let euler = |law: &dyn AttitudeControl| {
        let s = law.surface(&kin, &target);
        (cmd.thrust, law.control(&s, &target), s.e)
    };
    let (thrust, tau, attitude_err) = match &c.attitude {
        // the SE(3) loop reads U itself (docs/model.md §10.4)
        AttitudeLaw::Se3(g) => match g.command(&kin, &u, yaw_d, model.mass) {
            Some(g) => (g.thrust, g.tau, g.e_r),
            None => return diverged("SE(3) desired attitude (F_des = 0 or along c1d)", 0.0),
        },
        AttitudeLaw::Skyform(g) => match g.command(&kin, &u, yaw_d, model.mass) {
            Some(g) => (g.thrust, g.tau, g.e_r),
            None => return diverged("SO(3) desired attitude (F_des = 0 or along c1d)", 0.0),
        },
        AttitudeLaw::Px4(g) => {
            let Some(airframe) = c.airframe.as_ref() else {
                return diverged(
                    "PX4 attitude law without rotor limits (it needs the rotor-speed model)",
                    0.0,
                );
            };
            let st = &mut LawState {
                z: &x[l.ctrl + np..l.dim],
                z_dot: &mut rates_a[..l.dim - l.ctrl - np],
                dt: setup.dt,
            };
            match g.command(&kin, &u, yaw_d, model.mass, airframe, st) {
                Some(g) => (g.thrust, g.tau, g.e_q),
                None => return diverged("PX4 desired attitude (U = 0)", 0.0),
            }
        }
        AttitudeLaw::Ptsmc(law) => euler(law),
        AttitudeLaw::Ftsmc(law) => euler(law),
    };
    let (thrust, tau) = match external {
        Some(External::Full { thrust, tau }) => (*thrust, *tau),
        _ => (thrust, tau),
    };
    if !thrust.is_finite() {
        return diverged("thrust command T", thrust);
    }
    if let Some(bad) = non_finite(&tau) {
        return diverged("attitude command tau", bad);
    }

    // the tracking error and the limits are the truth's
    let e_true = match estimate {
        Some(_) => truth.position - desired.p,
        None => surface.e,
    };
    if let Some((name, bad)) = check_limits(&setup.limits, &e_true, &truth) {
        return diverged(name, bad);
    }

    let act = match external {
        Some(External::Rotors(w)) => match setup.plant.hold_speeds(w) {
            Some(a) => a,
            None => return diverged("rotor speeds (the plant has none)", 0.0),
        },
        _ => setup
            .plant
            .hold(&x[..l.filter], &Actuation::new(thrust, tau)),
    };
    let (thrust, tau) = (act.thrust, act.tau);
    *held = Held {
        act,
        attitude_cmd: cmd.attitude,
        inter_push,
        mode,
        gamma: match external {
            Some(External::Gamma(g)) if setup.planner.is_some() => Some(*g),
            Some(External::Setpoint { .. }) if setup.planner.is_some() => Some(desired.a),
            _ => None,
        },
        law_rates,
        wake: None,
        anchor,
    };
    *out = Sample {
        agent: i,
        kin: truth,
        reference,
        desired,
        e: e_true,
        s: surface.s,
        u,
        thrust,
        attitude_cmd: cmd.attitude,
        attitude_ref: xf,
        attitude_err,
        tau,
        disturbance: agent.disturbance.eval(t, &truth),
        f_hat,
        weight_max: weights.iter().fold(0.0f64, |m, w| m.max(w.abs())),
        guarded: cmd.guarded,
        rotor_demand: held.act.rotor_demand,
        rotor_clamped: held.act.rotor_clamped,
        infeasible: cmd.infeasible,
        vf: mode,
    };
    None
}

#[allow(clippy::too_many_arguments)]
pub(super) fn advance_agent(
    setup: &WorldSetup,
    l: Layout,
    i: usize,
    t: f64,
    x: &mut [f64],
    held: &Held,
    drive: &[f64],
    scratch: &mut Scratch,
) {
    let c = &setup.controller;
    let agent = &setup.agents[i];
    let plant = &*setup.plant;
    setup
        .integrator
        .advance(x, t, setup.dt, scratch, |ts, x, dx| {
            let kin = plant.kinematics(&x[..l.filter]);
            let mut f = agent.disturbance.eval(ts, &kin);
            if let Some(a) = held.wake {
                f.z += a;
            }
            if plant.reads_wind() {
                let w = agent.disturbance.wind(ts);
                plant.derivative_in_wind(&x[..l.filter], &held.act, &f, &w, &mut dx[..l.filter]);
            } else {
                plant.derivative(&x[..l.filter], &held.act, &f, &mut dx[..l.filter]);
            }
            let xf = v3(x, l.filter);
            let vf = v3(x, l.filter + 3);
            put(dx, l.filter, &vf);
            put(
                dx,
                l.filter + 3,
                &c.filter.accel(&held.attitude_cmd, &xf, &vf),
            );
            match &setup.planner {
                Some(apf) => {
                    let p = v3(x, l.plan);
                    let v = v3(x, l.plan + 3);
                    let a = held.gamma.unwrap_or_else(|| {
                        apf.acceleration(
                            &p,
                            &v,
                            &agent.reference_on(&held.anchor, ts),
                            &held.inter_push,
                            held.mode,
                            ts,
                        )
                    });
                    put(dx, l.plan, &v);
                    put(dx, l.plan + 3, &a);
                }
                None => dx[l.plan..l.plan + 6].fill(0.0),
            }
            if let Some(net) = &c.estimator {
                net.weight_rate(drive, &x[l.weights..l.ctrl], &mut dx[l.weights..l.ctrl]);
            }
            dx[l.ctrl..l.dim].copy_from_slice(&held.law_rates[..l.dim - l.ctrl]);
        });
}
