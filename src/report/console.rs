//! The tables `skyform run` prints: one row per variant with the worst numbers over all
//! agents, a diverged variant as one "diverged at t = …" cell, and for formations and
//! swarms the totals (worst agent and its id, closest approaches, stuck agents, agents
//! that used the virtual force).

use super::{nan_max, nan_min, sig3};
use skyform::metrics::{AgentMetrics, RunSummary};
use skyform::sim::Divergence;
use std::fmt::Write as _;

/// "diverged at t = 0.073 s (agent 0: tilt … (deg) = 91.2)": the whole cell of a
/// diverged run.
pub fn diverged(d: &Divergence) -> String {
    format!(
        "diverged at t = {} s (agent {}: {} = {})",
        sig3(d.t),
        d.agent,
        d.quantity,
        sig3(d.value)
    )
}

/// The largest value with the agent it belongs to; NaN wins (it is never folded away).
fn worst_by(
    agents: &[AgentMetrics],
    f: impl Fn(&AgentMetrics) -> Option<f64>,
    largest: bool,
) -> Option<(f64, usize)> {
    let mut best: Option<(f64, usize)> = None;
    for a in agents {
        let Some(v) = f(a) else { continue };
        best = match best {
            _ if v.is_nan() => return Some((v, a.agent)),
            None => Some((v, a.agent)),
            Some((b, _)) if (largest && v > b) || (!largest && v < b) => Some((v, a.agent)),
            keep => keep,
        };
    }
    best
}

/// Settling over all agents and axes: the latest, or "not settled" if any axis still
/// exceeded the tolerance at the end of the run; marked "†" when it settled after the
/// bound (the bound is missed).
fn settling(s: &RunSummary, attitude: bool, bound: f64) -> String {
    let mut latest = 0.0f64;
    for a in &s.agents {
        for st in if attitude { &a.attitude } else { &a.position } {
            match st.settling_time {
                None => return format!("not settled* / {} s", sig3(bound)),
                Some(t) if t.is_nan() => return format!("NaN / {} s", sig3(bound)),
                Some(t) => latest = latest.max(t),
            }
        }
    }
    let late = if latest > bound { "†" } else { "" };
    format!("{} / {} s{late}", sig3(latest), sig3(bound))
}

/// Lays out a table: columns padded to their widest cell, the first `left` columns
/// left-aligned and the others right-aligned; a cell starting with "diverged" in column
/// `left` spans the rest of its row and does not widen the column.
pub(super) fn layout(header: &[String], lines: &[Vec<String>], left: usize) -> String {
    let spans = |k: usize, c: &str| k == left && c.starts_with("diverged");
    let mut width: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for l in lines {
        for (k, c) in l.iter().enumerate().take(width.len()) {
            if !spans(k, c) {
                width[k] = width[k].max(c.chars().count());
            }
        }
    }
    let mut s = String::new();
    for l in std::iter::once(header).chain(lines.iter().map(Vec::as_slice)) {
        for (k, c) in l.iter().enumerate() {
            let pad = " ".repeat(
                width
                    .get(k)
                    .copied()
                    .unwrap_or(0)
                    .saturating_sub(c.chars().count()),
            );
            if spans(k, c) {
                s.push_str(c);
            } else if k <= left {
                let _ = write!(s, "{c}{pad}  ");
            } else {
                let _ = write!(s, "{pad}{c}  ");
            }
        }
        let end = s.trim_end().len();
        s.truncate(end);
        s.push('\n');
    }
    s
}

/// The printed table of a run's variants.
pub fn table(scenario: &str, results: &[(String, RunSummary)]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "scenario: {scenario}");
    let header: Vec<String> = [
        "variant",
        "status",
        "pos settle / bound",
        "att settle / bound",
        "max|e| after bound",
        "steady max|ez|",
        "ez ratio",
        "peak cmd T",
        "max τ TV/s",
    ]
    .map(String::from)
    .to_vec();
    let steady = |r: &RunSummary| worst_by(&r.agents, |a| a.steady_max_abs_ez, true);
    let base = results.first().and_then(|(_, r)| steady(r)).map(|v| v.0);
    let mut unsettled = false;
    let mut late = false;
    let mut lines = Vec::new();
    for (name, r) in results {
        if let Some(d) = &r.divergence {
            lines.push(vec![name.clone(), diverged(d)]);
            continue;
        }
        if r.agents.is_empty() {
            lines.push(vec![name.clone(), "no agents were observed".into()]);
            continue;
        }
        let pos = settling(r, false, r.bounds.position);
        let att = settling(r, true, r.bounds.attitude);
        unsettled |= pos.contains('*') || att.contains('*');
        late |= pos.contains('†') || att.contains('†');
        let after = if r.t_end > r.bounds.position {
            worst_by(
                &r.agents,
                |a| Some(a.max_position_error_after_bound()),
                true,
            )
            .map_or("-".into(), |(v, _)| format!("{} m", sig3(v)))
        } else {
            "- (run < bound)".into()
        };
        let st = steady(r);
        let ratio = match (base, st) {
            (Some(b), Some((x, _))) if x > 0.0 => sig3(b / x),
            _ => "-".into(),
        };
        let thrust = worst_by(&r.agents, |a| Some(a.peak_thrust), true);
        let tv = worst_by(
            &r.agents,
            |a| Some(a.tau_variation_per_s.iter().copied().fold(0.0, nan_max)),
            true,
        );
        lines.push(vec![
            name.clone(),
            r.status.to_string(),
            pos,
            att,
            after,
            st.map_or("-".into(), |(v, _)| format!("{} m", sig3(v))),
            ratio,
            thrust.map_or("-".into(), |(v, _)| format!("{} N", sig3(v))),
            tv.map_or("-".into(), |(v, _)| sig3(v)),
        ]);
    }
    s.push_str(&layout(&header, &lines, 1));
    if unsettled {
        let _ = writeln!(
            s,
            "* not settled: |e| still exceeded the tolerance at the end of the run, so it never \
             settled (e.g. a limit cycle larger than the tolerance); see max|e| after bound"
        );
    }
    if late {
        let _ = writeln!(
            s,
            "† settled after its bound: the predefined-time bound is missed (settled = every \
             axis within metrics.position_tol / attitude_tol for good)"
        );
    }
    let _ = writeln!(
        s,
        "numbers are the worst over all agents and axes; cmd T is the thrust the controller \
         commanded (not what rotors delivered)"
    );
    for (name, r) in results {
        if r.agents.len() > 1
            || r.agents.iter().any(|a| a.formation.is_some())
            || r.collisions
                .as_ref()
                .is_some_and(|c| !c.contacts.is_empty())
        {
            s.push_str(&totals(name, r));
        }
    }
    s
}

/// Torque total variation (rad/s² per s) above which a run of the paper's PTSMC is
/// taken to show its limit cycle (ours: 9 642 on §4.1, ≤ 200 for the skyform design).
const LIMIT_CYCLE_TV: f64 = 1000.0;

/// A note for each completed variant that flies the paper's PTSMC and shows its ≈ 5.7 Hz
/// limit cycle (torque variation above [`LIMIT_CYCLE_TV`]), naming what removes it.
pub fn limit_cycle_hint(results: &[(String, RunSummary)], ptsmc: &[bool]) -> Option<String> {
    let shows: Vec<(String, f64)> = results
        .iter()
        .zip(ptsmc)
        .filter(|((_, r), &p)| p && r.divergence.is_none())
        .filter_map(|((name, r), _)| {
            let tv = worst_by(
                &r.agents,
                |a| Some(a.tau_variation_per_s.iter().copied().fold(0.0, nan_max)),
                true,
            )?
            .0;
            (tv > LIMIT_CYCLE_TV).then(|| (name.clone(), tv))
        })
        .collect();
    if shows.is_empty() {
        return None;
    }
    let list: Vec<String> = shows
        .iter()
        .map(|(n, tv)| format!("{n} (max τ TV/s {})", sig3(*tv)))
        .collect();
    Some(format!(
        "note: {} fl{} the paper's PTSMC, whose ≈ 5.7 Hz limit cycle shows here: plots of the \
         steady state are an aliased band at the output rate. `kind = \"skyform\"` in \
         [controller.position] and [controller.attitude] (skyform's design, docs/flight.md) \
         bounds it away; `controller.filter.omega` (ω_f, 40 rad/s) moves it \
         (docs/flight.md, \"The ≈ 5.7 Hz limit cycle, measured\")",
        list.join(", "),
        if shows.len() == 1 { "ies" } else { "y" }
    ))
}
/// Contacts listed on the console (the rest are in summary.json).
const CONTACTS_SHOWN: usize = 5;

/// The formation / swarm totals of one variant.
pub fn totals(name: &str, r: &RunSummary) -> String {
    let mut s = String::new();
    let n = r.agents.len();
    let _ = writeln!(
        s,
        "{name}: {n} agent{}, worst over all of them{}:",
        if n == 1 { "" } else { "s" },
        r.divergence
            .as_ref()
            .map_or(String::new(), |d| format!(" up to t = {} s", sig3(d.t)))
    );
    let at = |v: Option<(f64, usize)>, unit: &str| {
        v.map_or("-".to_string(), |(v, a)| {
            format!("{} {unit} (agent {a})", sig3(v))
        })
    };
    if r.t_end > r.bounds.position {
        let _ = writeln!(
            s,
            "  max |P - ξ_d| after the bound   {}",
            at(
                worst_by(
                    &r.agents,
                    |a| Some(a.max_position_error_after_bound()),
                    true
                ),
                "m"
            )
        );
    }
    if let Some(c) = &r.collisions {
        let _ = writeln!(
            s,
            "  contacts / crashed              {} / {} agent{} (body radius {} m, on contact: {})",
            c.contacts.len(),
            c.crashed,
            if c.crashed == 1 { "" } else { "s" },
            sig3(c.body_radius),
            match c.on_contact {
                skyform::sim::contact::OnContact::Crash => "crash",
                skyform::sim::contact::OnContact::Record => "record",
            }
        );
        for k in c.contacts.iter().take(CONTACTS_SHOWN) {
            let with = match k.with {
                skyform::sim::contact::Other::Agent(j) => format!("agent {j}"),
                skyform::sim::contact::Other::Obstacle(j) => format!("obstacle {j}"),
                skyform::sim::contact::Other::Ground => "the ground".into(),
            };
            let _ = writeln!(
                s,
                "    t = {} s: agent {} touched {with} at {} m/s",
                sig3(k.t),
                k.agent,
                sig3(k.relative_speed)
            );
        }
        if c.contacts.len() > CONTACTS_SHOWN {
            let _ = writeln!(
                s,
                "    … {} more in summary.json",
                c.contacts.len() - CONTACTS_SHOWN
            );
        }
    }
    let form = |a: &AgentMetrics| a.formation.clone();
    if r.agents.iter().any(|a| a.formation.is_some()) {
        let sphere = worst_by(
            &r.agents,
            |a| {
                form(a).and_then(|f| {
                    f.min_obstacle_surface_distance
                        .iter()
                        .copied()
                        .filter(|v| *v != f64::INFINITY)
                        .reduce(nan_min)
                })
            },
            false,
        );
        let _ = writeln!(
            s,
            "  closest to an obstacle sphere   {}",
            sphere.map_or("- (no obstacles)".into(), |v| at(Some(v), "m"))
        );
        let pair = worst_by(
            &r.agents,
            |a| form(a).and_then(|f| f.min_agent_distance),
            false,
        );
        let _ = writeln!(
            s,
            "  closest between two agents      {}",
            pair.map_or(
                "- (no two agents came within metrics.pair_range)".into(),
                |v| at(Some(v), "m")
            )
        );
        let stuck = r
            .agents
            .iter()
            .filter(|a| a.formation.as_ref().is_some_and(|f| f.stuck))
            .count();
        let _ = writeln!(
            s,
            "  stuck                           {stuck} agent{}; longest stall {}",
            if stuck == 1 { "" } else { "s" },
            at(
                worst_by(&r.agents, |a| form(a).map(|f| f.longest_stall), true),
                "s"
            )
        );
        let captured = r.captured();
        let _ = writeln!(
            s,
            "  deadlock / capture              {} / {captured} agent{}; longest capture stretch {}",
            r.deadlocked(),
            if captured == 1 { "" } else { "s" },
            at(
                worst_by(&r.agents, |a| form(a).map(|f| f.capture_duration), true),
                "s"
            )
        );
        let _ = writeln!(
            s,
            "  encounters                      {} ({} below the safety distance {})",
            r.encounters.len(),
            r.encounters.iter().filter(|e| e.violation).count(),
            r.safety_distance
                .map_or("-".into(), |d| format!("{} m", sig3(d)))
        );
        let vf = r
            .agents
            .iter()
            .filter(|a| a.formation.as_ref().is_some_and(|f| f.vf_steps > 0))
            .count();
        let _ = writeln!(
            s,
            "  used the virtual force          {vf} agent{}",
            if vf == 1 { "" } else { "s" }
        );
        let _ = writeln!(
            s,
            "  largest planned ‖Γ‖             {}",
            at(
                worst_by(
                    &r.agents,
                    |a| form(a).map(|f| f.max_planned_acceleration),
                    true
                ),
                "m/s²"
            )
        );
        let _ = writeln!(
            s,
            "  largest final ‖ξ_d - ξ_r‖       {}",
            at(
                worst_by(&r.agents, |a| form(a).map(|f| f.final_plan_offset), true),
                "m"
            )
        );
    }
    s
}
