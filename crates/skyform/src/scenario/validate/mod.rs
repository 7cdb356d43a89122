//! Range and consistency checks of a deserialized scenario. Every message names the
//! field path, the value and the allowed range.

mod aero;
mod controller;
mod mission;
mod px4;
mod sensing;
mod world;

use super::{ScenarioFile, MAX_AGENTS, MAX_STEPS};
use crate::disturbance::DisturbanceTerm;
use crate::reference::Reference;
use crate::sim::IntegratorKind;
use controller::check_controller;
use std::fmt;

/// One problem with one field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `controller.position.eta1`.
    pub path: String,
    /// What is wrong, with the value and the allowed range.
    pub message: String,
    /// The variant whose merged setup is wrong, if the file has variants.
    pub variant: Option<String>,
    /// Index of the `[[variants]]` table that sets the field, if one does.
    pub in_variant: Option<usize>,
    /// 1-based line of the field in the file, when it is written there.
    pub line: Option<usize>,
    /// 1-based column.
    pub column: Option<usize>,
    /// The command-line override (`PATH=VALUE`, `VARIANT:PATH=VALUE`) that set the
    /// field, when one did: the error is then the override's, not the file's.
    pub set_by: Option<String>,
}

impl FieldError {
    /// An error without position.
    pub fn new(path: &str, message: String) -> Self {
        Self {
            path: path.to_string(),
            message,
            variant: None,
            in_variant: None,
            line: None,
            column: None,
            set_by: None,
        }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let (Some(l), Some(c)) = (self.line, self.column) {
            write!(f, "line {l}, column {c}: ")?;
        }
        let path = if self.path.is_empty() {
            "(top level)"
        } else {
            &self.path
        };
        write!(f, "`{path}` {}", self.message)?;
        if let Some(v) = &self.variant {
            write!(f, " (variant \"{v}\")")?;
        }
        if let Some(s) = &self.set_by {
            write!(f, " (set on the command line by `{s}`)")?;
        }
        Ok(())
    }
}

/// Variant names become folder names.
pub(super) fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s.len() <= 64
        && s != "."
        && s != ".."
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
}

#[derive(Clone, Copy)]
pub(super) enum B {
    Open(f64),
    Closed(f64),
    None,
}

pub(super) struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    pub(super) fn push(&mut self, path: &str, msg: String) {
        self.errors.push(FieldError::new(path, msg));
    }

    pub(super) fn interval(lo: B, hi: B) -> String {
        let l = match lo {
            B::Open(v) => format!("({v}"),
            B::Closed(v) => format!("[{v}"),
            B::None => "(-inf".into(),
        };
        let h = match hi {
            B::Open(v) => format!("{v})"),
            B::Closed(v) => format!("{v}]"),
            B::None => "inf)".into(),
        };
        format!("{l}, {h}")
    }

    pub(super) fn range(&mut self, path: &str, v: f64, lo: B, hi: B, unit: &str) {
        let ok = v.is_finite()
            && match lo {
                B::Open(l) => v > l,
                B::Closed(l) => v >= l,
                B::None => true,
            }
            && match hi {
                B::Open(h) => v < h,
                B::Closed(h) => v <= h,
                B::None => true,
            };
        if !ok {
            let unit = if unit.is_empty() {
                String::new()
            } else {
                format!(" {unit}")
            };
            let what = if v.is_finite() {
                "is out of range"
            } else {
                "is not a finite number"
            };
            self.push(
                path,
                format!(
                    "= {v}{unit} {what}; allowed {}{unit}",
                    Self::interval(lo, hi)
                ),
            );
        }
    }

    pub(super) fn positive(&mut self, path: &str, v: f64, unit: &str) {
        self.range(path, v, B::Open(0.0), B::None, unit);
    }

    fn non_negative(&mut self, path: &str, v: f64, unit: &str) {
        self.range(path, v, B::Closed(0.0), B::None, unit);
    }

    pub(super) fn finite(&mut self, path: &str, v: f64, unit: &str) {
        self.range(path, v, B::None, B::None, unit);
    }

    pub(super) fn vec3(&mut self, path: &str, v: &[f64; 3], unit: &str) {
        for (k, x) in v.iter().enumerate() {
            self.finite(&format!("{path}[{k}]"), *x, unit);
        }
    }

    fn eta(&mut self, path: &str, v: f64) {
        self.range(path, v, B::Open(0.0), B::Open(1.0), "");
    }
}

/// Checks every field of a deserialized file; returns all problems found.
pub(super) fn check(f: &ScenarioFile) -> Vec<FieldError> {
    let mut c = Checker { errors: Vec::new() };
    let s = &f.simulation;
    c.range("simulation.dt", s.dt, B::Open(0.0), B::Closed(0.1), "s");
    c.range(
        "simulation.duration",
        s.duration,
        B::Open(0.0),
        B::Closed(1e7),
        "s",
    );
    if s.dt.is_finite() && s.duration.is_finite() && s.dt > 0.0 {
        if s.dt > s.duration {
            c.push(
                "simulation.dt",
                format!(
                    "= {} s is larger than simulation.duration = {} s; allowed dt <= duration",
                    s.dt, s.duration
                ),
            );
        } else if s.duration / s.dt > MAX_STEPS as f64 {
            c.push(
                "simulation.duration",
                format!(
                    "= {} s needs {:.3e} steps of dt = {} s; allowed at most {MAX_STEPS} steps",
                    s.duration,
                    s.duration / s.dt,
                    s.dt
                ),
            );
        }
    }
    if s.output_every < 1 {
        c.push(
            "simulation.output_every",
            format!(
                "= {} is out of range; allowed an integer >= 1",
                s.output_every
            ),
        );
    }
    c.positive("simulation.limits.max_error", s.limits.max_error, "m");
    c.positive("simulation.limits.max_speed", s.limits.max_speed, "m/s");
    c.range(
        "simulation.limits.max_tilt_deg",
        s.limits.max_tilt_deg,
        B::Open(0.0),
        B::Closed(180.0),
        "deg",
    );

    // below ~100 ε a tolerance cannot be met in f64
    c.range(
        "simulation.tolerance.rtol",
        s.tolerance.rtol,
        B::Closed(1e-14),
        B::Open(1.0),
        "",
    );
    c.positive("simulation.tolerance.atol", s.tolerance.atol, "");

    let v = &f.vehicle;
    c.positive("vehicle.mass", v.mass, "kg");
    c.non_negative("vehicle.gravity", v.gravity, "m/s^2");
    for k in 0..3 {
        c.non_negative(&format!("vehicle.drag[{k}]"), v.drag[k], "N*s/m");
        c.positive(&format!("vehicle.inertia[{k}]"), v.inertia[k], "kg*m^2");
    }
    c.positive("vehicle.arm", v.arm, "m");
    c.positive("vehicle.mismatch.mass", v.mismatch.mass, "");
    c.positive("vehicle.mismatch.inertia", v.mismatch.inertia, "");
    c.non_negative("vehicle.mismatch.drag", v.mismatch.drag, "");
    let a = &v.aero;
    for k in 0..3 {
        c.non_negative(
            &format!("vehicle.aero.parasitic[{k}]"),
            a.parasitic[k],
            "N/(m/s)^2",
        );
    }
    c.non_negative("vehicle.aero.rotor_drag", a.rotor_drag, "kg/rad");
    c.non_negative("vehicle.aero.induced_inflow", a.induced_inflow, "kg/rad");
    c.non_negative(
        "vehicle.aero.translational_lift",
        a.translational_lift,
        "N/(m/s)^2",
    );
    c.non_negative("vehicle.aero.flapping", a.flapping, "kg*m/rad");
    if a.enabled && v.model != crate::plant::PlantModel::RotorSpeed {
        c.push(
            "vehicle.aero.enabled",
            "= true needs the rotor-speed plant (vehicle.model = \"rotor-speed\" or a \
             vehicle.preset): the model acts on each rotor's speed"
                .to_string(),
        );
    }
    let r = &v.rotors;
    c.positive("vehicle.rotors.yaw_coefficient", r.yaw_coefficient, "m");
    // one RK4 step of ḟ = (f_cmd − f)/τ_m per dt is stable and meaningful only for τ_m ≥ dt;
    // dopri5 adapts its sub-steps to the lag, so any τ_m > 0 is integrated accurately
    let (tm, dt) = (r.time_constant, f.simulation.dt);
    match f.simulation.integrator {
        IntegratorKind::Rk4 if !(tm == 0.0 || (tm.is_finite() && tm >= dt)) => c.push(
            "vehicle.rotors.time_constant",
            format!(
                "= {tm} s is out of range; allowed 0 (no lag) or [{dt}, inf) s (at least \
                 simulation.dt with integrator = \"rk4\"; integrator = \"dopri5\" takes any \
                 lag > 0)"
            ),
        ),
        IntegratorKind::Dopri5 => c.non_negative("vehicle.rotors.time_constant", tm, "s"),
        IntegratorKind::Rk4 => {}
    }
    if let Some(lo) = r.min_thrust {
        c.finite("vehicle.rotors.min_thrust", lo, "N");
    }
    if let Some(hi) = r.max_thrust {
        let lo = r.min_thrust.filter(|l| l.is_finite()).unwrap_or(0.0);
        c.range(
            "vehicle.rotors.max_thrust",
            hi,
            B::Open(lo.max(0.0)),
            B::None,
            "N",
        );
    }

    if v.model == crate::plant::PlantModel::RotorSpeed {
        check_rotor_speed(&mut c, v);
    }

    check_reference(&mut c, "reference", &f.reference);

    c.vec3("initial.position", &f.initial.position, "m");
    c.vec3("initial.velocity", &f.initial.velocity, "m/s");
    for k in 0..2 {
        c.range(
            &format!("initial.attitude_deg[{k}]"),
            f.initial.attitude_deg[k],
            B::Open(-90.0),
            B::Open(90.0),
            "deg",
        );
    }
    c.finite("initial.attitude_deg[2]", f.initial.attitude_deg[2], "deg");
    c.vec3(
        "initial.attitude_rate_deg",
        &f.initial.attitude_rate_deg,
        "deg/s",
    );
    c.non_negative("disturbance_scale", f.disturbance_scale, "");

    for (k, d) in f.disturbance.iter().enumerate() {
        let p = format!("disturbance[{k}]");
        match *d {
            DisturbanceTerm::Constant { value, .. } => {
                c.finite(&format!("{p}.value"), value, "m/s^2")
            }
            DisturbanceTerm::Sine {
                amplitude,
                frequency,
                phase,
                ..
            } => {
                c.finite(&format!("{p}.amplitude"), amplitude, "m/s^2");
                c.non_negative(&format!("{p}.frequency"), frequency, "rad/s");
                c.finite(&format!("{p}.phase"), phase, "rad");
            }
            DisturbanceTerm::QuadraticDrag { coefficient, .. } => {
                c.finite(&format!("{p}.coefficient"), coefficient, "1/m")
            }
            DisturbanceTerm::Gust { sigma, tau, .. } => {
                c.non_negative(&format!("{p}.sigma"), sigma, "m/s^2");
                c.range(&format!("{p}.tau"), tau, B::Open(0.0), B::Closed(1e6), "s");
            }
            DisturbanceTerm::Dryden {
                mean,
                sigma,
                altitude,
                airspeed,
                dt,
            } => {
                c.vec3(&format!("{p}.mean"), &mean, "m/s");
                for (a, s) in sigma.iter().enumerate() {
                    c.non_negative(&format!("{p}.sigma[{a}]"), *s, "m/s");
                }
                // MIL-F-8785C's low-altitude form holds below 1000 ft
                c.range(
                    &format!("{p}.altitude"),
                    altitude,
                    B::Open(0.0),
                    B::Closed(304.8),
                    "m",
                );
                c.positive(&format!("{p}.airspeed"), airspeed, "m/s");
                // RotorPy sub-steps beyond 0.05 s; the wind is held per sample
                c.range(&format!("{p}.dt"), dt, B::Open(0.0), B::Closed(0.05), "s");
            }
        }
    }

    check_controller(&mut c, f);
    sensing::check_sensing(&mut c, f);

    if let Some(p) = &f.planner {
        c.non_negative("planner.c1", p.c1, "1/s^2");
        c.non_negative("planner.c2", p.c2, "1/s");
        c.non_negative("planner.k_rep", p.k_rep, "m^4/s^2");
        c.positive("planner.range", p.range, "m");
        c.positive("planner.cbf.a_max", p.cbf.a_max, "m/s^2");
        c.positive("planner.cbf.gamma", p.cbf.gamma, "");
        c.positive("planner.cbf.safety_distance", p.cbf.safety_distance, "m");
        if p.range.is_finite() && p.range > 0.0 {
            c.range(
                "planner.min_distance",
                p.min_distance,
                B::Open(0.0),
                B::Open(p.range),
                "m",
            );
        }
        if let Some(limit) = p.attraction_limit {
            c.positive("planner.attraction_limit", limit, "m");
        }
        c.range(
            "planner.virtual_force.alpha_deg",
            p.virtual_force.alpha_deg,
            B::Open(0.0),
            B::Open(180.0),
            "deg",
        );
        c.range(
            "planner.virtual_force.beta_deg",
            p.virtual_force.beta_deg,
            B::Open(0.0),
            B::Open(180.0),
            "deg",
        );
    } else if !f.obstacles.is_empty() {
        c.push(
            "obstacles",
            "are given but there is no [planner] to avoid them; add a [planner] table".into(),
        );
    }
    for (k, o) in f.obstacles.iter().enumerate() {
        world::check_obstacle(&mut c, &format!("obstacles[{k}]"), o);
    }

    let fm = &f.formation;
    for (k, o) in fm.offsets.iter().enumerate() {
        c.vec3(&format!("formation.offsets[{k}]"), o, "m");
    }
    if let Some(n) = fm.followers {
        if n != fm.offsets.len() as u64 {
            c.push(
                "formation.followers",
                format!(
                    "= {n} does not match the {} entries of formation.offsets; they must be equal",
                    fm.offsets.len()
                ),
            );
        }
    }
    if !fm.references.is_empty() && fm.references.len() != fm.offsets.len() {
        c.push(
            "formation.references",
            format!(
                "has {} entries but formation.offsets has {}; give one reference per follower",
                fm.references.len(),
                fm.offsets.len()
            ),
        );
    }
    for (k, r) in fm.references.iter().enumerate() {
        check_reference(&mut c, &format!("formation.references[{k}]"), r);
    }
    if fm.reference == super::FormationReference::Received {
        if f.planner.is_none() {
            c.push(
                "formation.reference",
                "= \"received\" needs a [planner]: the followers fly on the leader's planned \
                 state, which only the planner has; add [planner] or use \"curve\""
                    .into(),
            );
        }
        if !fm.references.is_empty() {
            c.push(
                "formation.reference",
                "= \"received\" cannot be combined with formation.references (followers with \
                 their own references fly those); drop one of the two"
                    .into(),
            );
        }
    }
    mission::check_shapes(&mut c, f);
    if let Some(l) = &fm.lattice {
        if !fm.offsets.is_empty() {
            c.push(
                "formation.lattice",
                "cannot be combined with formation.offsets; give one or the other".into(),
            );
        }
        let n = l.count.iter().try_fold(1u64, |a, &b| a.checked_mul(b));
        if l.count.contains(&0) || n.is_none_or(|n| n > MAX_AGENTS) {
            c.push(
                "formation.lattice.count",
                format!(
                    "= {:?}: each count must be >= 1 and the product at most {MAX_AGENTS}",
                    l.count
                ),
            );
        }
        c.positive("formation.lattice.spacing", l.spacing, "m");
    }
    if fm.offsets.len() as u64 + 1 > MAX_AGENTS {
        c.push(
            "formation.offsets",
            format!(
                "has {} entries; allowed at most {}",
                fm.offsets.len(),
                MAX_AGENTS - 1
            ),
        );
    }
    if (fm.lattice.is_some() || !fm.offsets.is_empty()) && f.planner.is_none() {
        // allowed: agents then fly their references independently
    }

    let m = &f.metrics;
    c.positive("metrics.position_tol", m.position_tol, "m");
    c.positive("metrics.attitude_tol", m.attitude_tol, "rad");
    c.non_negative("metrics.steady_window[0]", m.steady_window[0], "s");
    c.finite("metrics.steady_window[1]", m.steady_window[1], "s");
    if m.steady_window[0].is_finite()
        && m.steady_window[1].is_finite()
        && m.steady_window[1] <= m.steady_window[0]
    {
        c.push(
            "metrics.steady_window",
            format!("= {:?}: the end must be after the start", m.steady_window),
        );
    }
    c.positive("metrics.stuck_time", m.stuck_time, "s");
    c.range(
        "metrics.stall_fraction",
        m.stall_fraction,
        B::Closed(0.0),
        B::Closed(1.0),
        "",
    );
    c.non_negative("metrics.stall_lag", m.stall_lag, "m");
    c.positive("metrics.pair_range", m.pair_range, "m");
    c.positive("metrics.capture_distance", m.capture_distance, "m");
    c.positive("metrics.capture_time", m.capture_time, "s");
    c.positive("metrics.lost_distance", m.lost_distance, "m");
    c.non_negative("metrics.propeller_radius", m.propeller_radius, "m");
    if let Some(d) = m.safety_distance {
        c.positive("metrics.safety_distance", d, "m");
    }
    if let Some(link) = &f.communication {
        let agents = match &f.formation.lattice {
            Some(l) => l.count.iter().try_fold(1u64, |n, c| n.checked_mul(*c)),
            None => Some(f.formation.offsets.len() as u64 + 1),
        }
        .unwrap_or(u64::MAX);
        for (path, message) in link.check(s.dt, s.duration, agents) {
            c.push(&path, message);
        }
        if f.planner.is_none() {
            c.push(
                "communication",
                "is given but there is no [planner] whose inter-agent terms would use it; add a [planner] table".into(),
            );
        }
    }
    if let Some(mc) = &f.montecarlo {
        for (path, message) in mc.check(f) {
            c.push(&path, message);
        }
    }
    world::check_world(&mut c, f);
    aero::check_aerodynamics(&mut c, f);
    c.errors.extend(super::output::check(f));
    c.errors
}

fn check_reference(c: &mut Checker, pre: &str, r: &Reference) {
    match r {
        Reference::Waypoints(w) => mission::check_waypoints(c, pre, w),
        Reference::Hover { position } => c.vec3(&format!("{pre}.position"), position, "m"),
        Reference::Line { start, velocity } => {
            c.vec3(&format!("{pre}.start"), start, "m");
            c.vec3(&format!("{pre}.velocity"), velocity, "m/s");
        }
        Reference::Helix {
            center,
            radius,
            rate,
            climb,
            phase,
        } => {
            c.vec3(&format!("{pre}.center"), center, "m");
            c.non_negative(&format!("{pre}.radius"), *radius, "m");
            c.finite(&format!("{pre}.rate"), *rate, "rad/s");
            c.finite(&format!("{pre}.climb"), *climb, "m/s");
            c.finite(&format!("{pre}.phase"), *phase, "rad");
        }
    }
}

/// The rotor-speed model's fields (docs/model.md §2.5).
fn check_rotor_speed(c: &mut Checker, v: &crate::plant::VehicleParams) {
    let r = &v.rotors;
    c.positive(
        "vehicle.rotors.thrust_coefficient",
        r.thrust_coefficient,
        "N/(rad/s)^2",
    );
    c.positive(
        "vehicle.rotors.moment_coefficient",
        r.moment_coefficient,
        "N*m/(rad/s)^2",
    );
    c.non_negative("vehicle.rotors.min_speed", r.min_speed, "rad/s");
    let lo = if r.min_speed.is_finite() {
        r.min_speed.max(0.0)
    } else {
        0.0
    };
    c.range(
        "vehicle.rotors.max_speed",
        r.max_speed,
        B::Open(lo),
        B::None,
        "rad/s",
    );
    for (k, d) in r.directions.iter().enumerate() {
        if *d != 1.0 && *d != -1.0 {
            c.push(
                &format!("vehicle.rotors.directions[{k}]"),
                format!("= {d} is out of range; allowed 1 or -1"),
            );
        }
    }
    if let Some(p) = &r.positions {
        for (i, xy) in p.iter().enumerate() {
            for (k, x) in xy.iter().enumerate() {
                c.finite(&format!("vehicle.rotors.positions[{i}][{k}]"), *x, "m");
            }
        }
    }
    let finite = r.thrust_coefficient > 0.0 && r.moment_coefficient > 0.0;
    if finite && c.errors.is_empty() && crate::plant::rotor::mixer_of(v).is_none() {
        c.push(
            "vehicle.rotors.positions",
            "make the allocation matrix singular; allowed: four rotors whose thrusts can \
             produce any collective thrust and torque (e.g. an X or a +)"
                .into(),
        );
    }
}
