//! The sweep tables of docs/results.md (§4.2: Γ and ω_f; §4.3 detour: the attraction
//! limit), run by `skyform paper` next to the claims so that their numbers come from one
//! command.

use super::claims::fmt;
use super::{Job, RunResult};
use crate::Failure;
use anyhow::anyhow;
use skyform::control::{AttitudeLaw, FtsmcAttitude, FtsmcPosition, PositionLaw};
use skyform::scenario::{EstimatorFile, Scenario, ScenarioFile};
use std::collections::BTreeMap;
use std::fmt::Write as _;

const S42: &str = include_str!("../../../scenarios/paper-4.2.toml");
const S43D: &str = include_str!("../../../scenarios/paper-4.3-detour.toml");
const HEAD_ON: &str = include_str!("../../../scenarios/planner-head-on.toml");
const TWO: &str = include_str!("../../../scenarios/planner-two-agents.toml");
const RIGID: &str = include_str!("../../../scenarios/rigid-4.1.toml");

/// Planner checks: (id, scenario, virtual force on, rule, what the row is).
const PLANNER: [(&str, &str, bool, &str, &str); 6] = [
    (
        "off",
        HEAD_ON,
        false,
        "head-on",
        "one agent, virtual force off",
    ),
    ("paper", HEAD_ON, true, "paper", "one agent, `paper` rule"),
    (
        "head-on",
        HEAD_ON,
        true,
        "head-on",
        "one agent, `head-on` rule",
    ),
    (
        "detour",
        HEAD_ON,
        true,
        "detour",
        "one agent, `detour` rule (no attraction limit)",
    ),
    (
        "two-head-on",
        TWO,
        true,
        "head-on",
        "two agents head-on, `head-on` rule",
    ),
    (
        "two-detour",
        TWO,
        true,
        "detour",
        "two agents head-on, `detour` rule",
    ),
];

/// Rigid-body rows beyond the scenario's variants: (id, base variant, motor lag s, FTSMC).
const RIGID_EXTRA: [(&str, &str, f64, bool); 4] = [
    ("rigid-ideal + 5 ms lag", "rigid-ideal", 0.005, false),
    ("rigid-ideal + 10 ms lag", "rigid-ideal", 0.01, false),
    ("rigid-lag, FTSMC", "rigid-lag", 0.02, true),
    ("rigid-limits, FTSMC", "rigid-limits", -1.0, true),
];

/// What each rigid-body variant changes.
fn rigid_change(name: &str) -> &'static str {
    match name {
        "paper-model" => "the paper's model (eq 7–10)",
        "rigid-ideal" => "rigid body, ideal rotors",
        "rigid-lag" => "20 ms motor lag",
        "rigid-limits" => "rotors 0…8 N (thrust-to-weight 3), the paper's J",
        "rigid-realistic" => "J = diag(0.0123, 0.0123, 0.0224), 20 ms lag, 0…8 N",
        "rigid-ideal + 5 ms lag" => "5 ms motor lag",
        "rigid-ideal + 10 ms lag" => "10 ms motor lag",
        "rigid-lag, FTSMC" => "the FTSMC baseline (position and attitude), 20 ms lag",
        "rigid-limits, FTSMC" => "the FTSMC baseline, rotors 0…8 N",
        _ => "",
    }
}

/// Γ values of the §4.2 sweep.
const GAMMA: [f64; 5] = [1.0, 3.0, 10.0, 30.0, 100.0];
/// ω_f values of the §4.2 sweep (rad/s; 40 is the default).
const OMEGA: [f64; 6] = [20.0, 30.0, 40.0, 60.0, 80.0, 120.0];
/// Attraction limits of the §4.3 detour sweep (m; `None` = eq 16 as written).
const LIMIT: [Option<f64>; 5] = [Some(2.0), Some(5.0), Some(10.0), Some(20.0), None];

fn parse(text: &str) -> Result<Scenario, Failure> {
    Scenario::from_toml(text).map_err(|e| Failure::from(anyhow!("shipped scenario: {e}")))
}

fn job(id: String, file: ScenarioFile, name: &str, variant: &str) -> Job {
    Job {
        rel: format!("runs/tables/{id}"),
        id: format!("table|{id}"),
        scenario: name.to_string(),
        variant: skyform::scenario::Variant {
            name: variant.to_string(),
            file,
        },
    }
}

/// The runs behind the tables.
pub(super) fn jobs() -> Result<Vec<Job>, Failure> {
    let mut jobs = Vec::new();
    let s42 = parse(S42)?;
    let (plain, rbf) = (&s42.variants[0], &s42.variants[1]);
    for g in GAMMA {
        let mut f = rbf.file.clone();
        if let Some(EstimatorFile::Rbf(r)) = &mut f.controller.estimator {
            r.learning_rate = g;
        }
        jobs.push(job(format!("gamma-{g}"), f, &s42.name, &rbf.name));
    }
    for w in OMEGA {
        for v in [plain, rbf] {
            let mut f = v.file.clone();
            f.controller.filter.omega = w;
            jobs.push(job(format!("omega-{w}/{}", v.name), f, &s42.name, &v.name));
        }
    }
    let s43 = parse(S43D)?;
    let v = &s43.variants[0];
    for l in LIMIT {
        let mut f = v.file.clone();
        if let Some(p) = &mut f.planner {
            p.attraction_limit = l;
        }
        let id = l.map_or("limit-none".into(), |l| format!("limit-{l}"));
        jobs.push(job(id, f, &s43.name, &v.name));
    }
    for (id, text, on, rule, _) in PLANNER {
        let t = format!("{text}[planner.virtual_force]\nenabled = {on}\nrule = \"{rule}\"\n");
        let s = parse(&t)?;
        jobs.push(job(
            format!("planner-{id}"),
            s.variants[0].file.clone(),
            &s.name,
            "default",
        ));
    }
    let rigid = parse(RIGID)?;
    for v in &rigid.variants {
        jobs.push(job(
            format!("rigid/{}", v.name),
            v.file.clone(),
            &rigid.name,
            &v.name,
        ));
    }
    for (id, base, lag, ftsmc) in RIGID_EXTRA {
        let v = rigid
            .variants
            .iter()
            .find(|v| v.name == base)
            .ok_or_else(|| Failure::from(anyhow!("rigid-4.1 has no variant {base}")))?;
        let mut f = v.file.clone();
        if lag >= 0.0 {
            f.vehicle.rotors.time_constant = lag;
        }
        if ftsmc {
            f.controller.position = PositionLaw::Ftsmc(FtsmcPosition::default());
            f.controller.attitude = AttitudeLaw::Ftsmc(FtsmcAttitude::default());
        }
        jobs.push(job(format!("rigid/{id}"), f, &rigid.name, base));
    }
    Ok(jobs)
}

/// The rigid-body variants in table order (the scenario's, then the extra rows).
fn rigid_rows() -> Result<Vec<String>, Failure> {
    let mut rows: Vec<String> = parse(RIGID)?
        .variants
        .iter()
        .map(|v| v.name.clone())
        .collect();
    rows.extend(RIGID_EXTRA.iter().map(|r| r.0.to_string()));
    Ok(rows)
}

fn steady(r: &RunResult) -> Option<f64> {
    r.summary.agents[0]
        .steady_max_abs_ez
        .filter(|_| r.summary.divergence.is_none())
}

fn tv(r: &RunResult) -> f64 {
    r.summary.agents[0]
        .tau_variation_per_s
        .iter()
        .fold(0.0, |a, &b| a.max(b))
}

fn or_diverged(r: &RunResult, text: String) -> String {
    match &r.summary.divergence {
        Some(d) => format!("diverges at {} s", fmt(d.t)),
        None => text,
    }
}

/// The tables as docs/results.md blocks, named.
pub(super) fn tables(
    results: &BTreeMap<String, RunResult>,
) -> Result<Vec<(&'static str, String)>, Failure> {
    let get = |k: &str| {
        results
            .get(&format!("table|{k}"))
            .or_else(|| results.get(k))
            .ok_or_else(|| Failure::from(anyhow!("run {k} missing")))
    };
    let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => fmt(a / b),
        _ => "—".into(),
    };
    let cell = |v: Option<f64>| v.map_or("—".into(), fmt);

    let plain = get("4.2/ptsmc")?;
    let mut g = String::from("| Γ | steady max \\|e_z\\| RBF (m) | ratio to PTSMC | e_z settling (s) | max \\|Ŵ\\| | τ TV (rad/s³) |\n|---|---|---|---|---|---|\n");
    for v in GAMMA {
        let r = get(&format!("gamma-{v}"))?;
        let a = &r.summary.agents[0];
        let settle = a.position[2].settling_time.map_or("never".into(), fmt);
        let _ = writeln!(
            g,
            "| {} | {} | {} | {} | {} | {} |",
            fmt(v),
            or_diverged(r, cell(steady(r))),
            ratio(steady(plain), steady(r)),
            settle,
            fmt(a.max_abs_weight),
            fmt(tv(r))
        );
    }

    let mut w = String::from("| ω_f (rad/s) | PTSMC steady max \\|e_z\\| (m) | RBF steady max \\|e_z\\| (m) | ratio | RBF τ TV (rad/s³) |\n|---|---|---|---|---|\n");
    for v in OMEGA {
        let p = get(&format!("omega-{v}/ptsmc"))?;
        let r = get(&format!("omega-{v}/rbf-ptsmc"))?;
        let label = if v == 40.0 {
            "40 (default)".to_string()
        } else {
            fmt(v)
        };
        let _ = writeln!(
            w,
            "| {label} | {} | {} | {} | {} |",
            or_diverged(p, cell(steady(p))),
            or_diverged(r, cell(steady(r))),
            ratio(steady(p), steady(r)),
            or_diverged(r, fmt(tv(r)))
        );
    }

    let mut l = String::from("| limit (m) | status | longest stall (s) | closest to a sphere (m) | max ‖Γ‖ (m/s²) | leader max \\|P − ξ_d\\| after 5.5 s (m) |\n|---|---|---|---|---|---|\n");
    for v in LIMIT {
        let id = v.map_or("limit-none".into(), |v| format!("limit-{v}"));
        let r = get(&id)?;
        let s = &r.summary;
        let worst = |f: &dyn Fn(&skyform::metrics::FormationMetrics) -> f64, min: bool| {
            let it = s.agents.iter().filter_map(|a| a.formation.as_ref()).map(f);
            if min {
                it.fold(f64::INFINITY, f64::min)
            } else {
                it.fold(f64::NEG_INFINITY, f64::max)
            }
        };
        let sphere = worst(
            &|f| {
                f.min_obstacle_surface_distance
                    .iter()
                    .copied()
                    .fold(f64::INFINITY, f64::min)
            },
            true,
        );
        let gamma = worst(&|f| f.max_planned_acceleration, false);
        let (stall, lead) = match &s.divergence {
            Some(_) => ("—".to_string(), "—".to_string()),
            None => (
                fmt(worst(&|f| f.longest_stall, false)),
                fmt(s.agents[0]
                    .position
                    .iter()
                    .map(|p| p.max_abs_after_bound)
                    .fold(0.0, f64::max)),
            ),
        };
        let _ = writeln!(
            l,
            "| {} | {} | {stall} | {} | {} | {lead} |",
            v.map_or("none".into(), fmt),
            or_diverged(r, "completed".into()),
            fmt(sphere),
            fmt(gamma)
        );
    }
    let mut p = String::from("| case | longest stall (s) | stuck | closest approach (m) | final ‖ξ_d − ξ_r‖ (m) | max ‖Γ‖ (m/s²) | max \\|P − ξ_d\\| after 5.5 s (m) |\n|---|---|---|---|---|---|---|\n");
    for (id, text, _, _, what) in PLANNER {
        let r = get(&format!("planner-{id}"))?;
        let a = &r.summary.agents[0];
        let f = a
            .formation
            .as_ref()
            .ok_or_else(|| anyhow!("planner-{id}: no planner metrics"))?;
        // one agent: distance to the sphere's centre (R_k = 10 m); two: between the agents
        let closest = if text == TWO {
            f.min_agent_distance
                .map_or("—".into(), |d| format!("{} between the agents", fmt(d)))
        } else {
            format!("{} from the centre", fmt(f.min_obstacle_center_distance[0]))
        };
        let _ = writeln!(
            p,
            "| {what} | {} | {} | {closest} | {} | {} | {} |",
            or_diverged(r, fmt(f.longest_stall)),
            if f.stuck { "yes" } else { "no" },
            fmt(f.final_plan_offset),
            fmt(f.max_planned_acceleration),
            fmt(a.max_position_error_after_bound())
        );
    }

    let mut rg = String::from("| variant | what changes | result | steady max \\|e_z\\| (mm) | peak rotor demand (N) |\n|---|---|---|---|---|\n");
    for name in rigid_rows()? {
        let r = get(&format!("rigid/{name}"))?;
        let a = &r.summary.agents[0];
        let result = match &r.summary.divergence {
            Some(d) => format!("**diverges** at {} s ({})", fmt(d.t), d.quantity),
            None => match r.summary.position_settling() {
                Some(t) => format!("position settles {} s", fmt(t)),
                None => "position never settles to 0.01 m".into(),
            },
        };
        let steady_mm = match r.summary.divergence {
            Some(_) => "—".to_string(),
            None => cell(a.steady_max_abs_ez.map(|e| e * 1e3)),
        };
        let _ = writeln!(
            rg,
            "| `{name}` | {} | {result} | {} | {} |",
            rigid_change(&name),
            steady_mm,
            fmt(a.peak_rotor_demand)
        );
    }
    Ok(vec![
        ("sweep-gamma", g),
        ("sweep-omega", w),
        ("sweep-attraction-limit", l),
        ("planner-checks", p),
        ("rigid", rg),
    ])
}
