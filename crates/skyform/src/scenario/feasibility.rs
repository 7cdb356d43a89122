//! Load-time feasibility of a waypoint mission (ours; docs/model.md §16.4): the thrust
//! acceleration U = ξ̈_r + g e₃ each agent's reference asks for, formation changes
//! included, against the thrust and tilt the airframe and its position law allow. An
//! infeasible mission is an error naming the agent, the segment, the need and the limit.

use super::{FieldError, ScenarioFile};
use crate::control::PositionLaw;
use crate::math::Vec3;
use crate::reference::{OffsetPath, Reference};

/// Samples per segment at which the acceleration is evaluated (and both ends).
pub const SAMPLES: usize = 200;

/// What the airframe and the position law allow, with where each limit comes from.
struct Limits {
    /// Largest ‖U‖ (m/s²).
    thrust: f64,
    thrust_from: String,
    /// Smallest u_z (m/s²).
    floor: f64,
    floor_from: &'static str,
    /// Largest tilt of U from vertical (deg).
    tilt_deg: f64,
    tilt_from: &'static str,
}

fn limits(f: &ScenarioFile) -> Limits {
    let flown = f.vehicle.actual();
    let rotors = flown.thrust_range().1;
    let mut l = Limits {
        thrust: rotors / flown.mass,
        thrust_from: format!(
            "the rotors' total thrust {rotors:.4} N / flown mass {} kg",
            flown.mass
        ),
        floor: 0.0,
        floor_from: "u_z > 0 (the airframe cannot pull down)",
        tilt_deg: 90.0,
        tilt_from: "90° (the airframe cannot fly inverted)",
    };
    match &f.controller.position {
        PositionLaw::Skyform(g) if g.limit => {
            let share = g.thrust_share * rotors / f.vehicle.mass;
            if share < l.thrust {
                l.thrust = share;
                l.thrust_from = format!(
                    "controller.position.thrust_share {} × {rotors:.4} N / vehicle.mass {} kg",
                    g.thrust_share, f.vehicle.mass
                );
            }
            l.floor = g.min_accel;
            l.floor_from = "controller.position.min_accel";
            l.tilt_deg = g.max_tilt_deg;
            l.tilt_from = "controller.position.max_tilt_deg";
        }
        PositionLaw::Skyform(_) => {}
        _ => {
            let guard = &f.controller.guard;
            if let Some(t) = guard.max_thrust.map(|t| t / f.vehicle.mass) {
                if t < l.thrust {
                    l.thrust = t;
                    l.thrust_from = format!(
                        "controller.guard.max_thrust {} N / vehicle.mass {} kg",
                        guard.max_thrust.unwrap_or_default(),
                        f.vehicle.mass
                    );
                }
            }
            if guard.uz_floor {
                l.floor = guard.uz_min;
                l.floor_from = "controller.guard.uz_min";
            }
            if let Some(t) = guard.max_tilt_deg {
                l.tilt_deg = t;
                l.tilt_from = "controller.guard.max_tilt_deg";
            }
        }
    }
    l
}

/// The worst sample of one limit: (excess ratio, agent, segment, t, need).
type Worst = Option<(f64, usize, usize, f64, f64)>;

fn keep(w: &mut Worst, ratio: f64, at: (usize, usize, f64), need: f64) {
    if ratio > 1.0 && w.is_none_or(|(r, ..)| ratio > r) {
        *w = Some((ratio, at.0, at.1, at.2, need));
    }
}

/// Errors for the agents whose waypoint references the airframe cannot fly.
pub(super) fn check(f: &ScenarioFile, errors: &mut Vec<FieldError>) {
    let agents = f.agent_offsets().len();
    // agent, its reference's path in the file, the reference, its formation change
    let mut flown: Vec<(usize, String, &Reference, Option<OffsetPath>)> = Vec::new();
    if f.reference.waypoints().is_some() {
        flown.push((0, "reference".into(), &f.reference, None));
    }
    for i in 1..agents {
        match f.formation.references.get(i - 1) {
            Some(r) if r.waypoints().is_some() => {
                flown.push((i, format!("formation.references[{}]", i - 1), r, None));
            }
            Some(_) => {}
            None => {
                if let Some(path) = f.shape_path(i) {
                    flown.push((i, "reference".into(), &f.reference, Some(path)));
                }
            }
        }
    }
    let l = limits(f);
    let g = Vec3::new(0.0, 0.0, f.vehicle.gravity);
    let (mut thrust, mut floor, mut tilt): (Worst, Worst, Worst) = (None, None, None);
    let mut bad = vec![false; flown.len()];
    for (n, (agent, _, r, shape)) in flown.iter().enumerate() {
        let Some(times) = r.waypoints().and_then(|w| w.spline()).map(|s| &s.times) else {
            continue;
        };
        for (k, w) in times.windows(2).enumerate() {
            for j in 0..=SAMPLES {
                let t = w[0] + (w[1] - w[0]) * j as f64 / SAMPLES as f64;
                let mut a = r.eval(t).a;
                if let Some(path) = shape {
                    a += path.eval(t).2;
                }
                let u = a + g;
                let norm = u.norm();
                let horizontal = u.x.hypot(u.y);
                let angle = horizontal.atan2(u.z).to_degrees();
                let at = (*agent, k, t);
                let before = (thrust, floor, tilt);
                keep(&mut thrust, norm / l.thrust, at, norm);
                if u.z < l.floor {
                    // ratio ≥ 1 grows with the shortfall below the floor
                    keep(&mut floor, 1.0 + (l.floor - u.z), at, u.z);
                }
                keep(&mut tilt, angle / l.tilt_deg, at, angle);
                bad[n] |= before != (thrust, floor, tilt);
            }
        }
    }
    let count = bad.iter().filter(|b| **b).count();
    let others = match count {
        0 | 1 => String::new(),
        c => format!("; {} other agent(s) also exceed a limit", c - 1),
    };
    let segment = |agent: usize, k: usize| {
        let (path, r) = flown
            .iter()
            .find(|(a, ..)| *a == agent)
            .map(|(_, p, r, _)| (p.as_str(), *r))
            .unwrap_or(("reference", &f.reference));
        let t = r
            .waypoints()
            .and_then(|w| w.spline())
            .map(|s| (s.times[k], s.times[k + 1]))
            .unwrap_or_default();
        let shaped = if agent > 0 && path == "reference" && f.shape_path(agent).is_some() {
            " with its formation change"
        } else {
            ""
        };
        (
            path.to_string(),
            format!(
                "segment {k} (points[{k}] → points[{}], t = {} … {} s) of agent {agent}{shaped}",
                k + 1,
                t.0,
                t.1
            ),
        )
    };
    let advice = "slow the mission down (later times or a lower speed), or move the points";
    if let Some((_, agent, k, t, need)) = thrust {
        let (path, seg) = segment(agent, k);
        errors.push(FieldError::new(
            &path,
            format!(
                "is infeasible: {seg} needs a thrust acceleration ‖ξ̈ + g e₃‖ = {need:.3} m/s² at \
                 t = {t:.3} s, beyond the limit {:.3} m/s² ({}); {advice}{}",
                l.thrust, l.thrust_from, others
            ),
        ));
    }
    if let Some((_, agent, k, t, need)) = floor {
        let (path, seg) = segment(agent, k);
        errors.push(FieldError::new(
            &path,
            format!(
                "is infeasible: {seg} needs a vertical thrust acceleration u_z = {need:.3} m/s² \
                 at t = {t:.3} s (a descent faster than the airframe can fall), below the \
                 limit {:.3} m/s² ({}); {advice}{}",
                l.floor, l.floor_from, others
            ),
        ));
    }
    if let Some((_, agent, k, t, need)) = tilt {
        let (path, seg) = segment(agent, k);
        errors.push(FieldError::new(
            &path,
            format!(
                "is infeasible: {seg} needs a tilt of {need:.2}° (the thrust direction of \
                 ξ̈ + g e₃) at t = {t:.3} s, beyond the limit {}° ({}); {advice}{}",
                l.tilt_deg, l.tilt_from, others
            ),
        ));
    }
}
