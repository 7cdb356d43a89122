//! The README's swarm numbers (`scenarios/swarm-1000.toml`, 1 000 agents, 30 s), pinned:
//! the default `head-on` rule and `detour`. The heaviest test (≈ 1 min of CPU per run).

use crate::common::{scenario_path, simulate};
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;

struct Totals {
    sphere: f64,
    agents: f64,
    stuck: usize,
    used_vf: usize,
    gamma: f64,
    final_offset: f64,
    worst_error: f64,
}

fn totals(sum: &RunSummary) -> Totals {
    let f: Vec<_> = sum
        .agents
        .iter()
        .map(|a| a.formation.as_ref().expect("planner metrics"))
        .collect();
    Totals {
        sphere: f
            .iter()
            .flat_map(|x| x.min_obstacle_surface_distance.iter().copied())
            .fold(f64::INFINITY, f64::min),
        agents: f
            .iter()
            .filter_map(|x| x.min_agent_distance)
            .fold(f64::INFINITY, f64::min),
        stuck: f.iter().filter(|x| x.stuck).count(),
        used_vf: f.iter().filter(|x| x.vf_steps > 0).count(),
        gamma: f
            .iter()
            .map(|x| x.max_planned_acceleration)
            .fold(0.0, f64::max),
        final_offset: f.iter().map(|x| x.final_plan_offset).fold(0.0, f64::max),
        worst_error: sum
            .agents
            .iter()
            .map(|a| a.max_position_error_after_bound())
            .fold(0.0, f64::max),
    }
}

fn run(rule: &str) -> Totals {
    let text = std::fs::read_to_string(scenario_path("swarm-1000.toml")).expect("shipped");
    let ov = [(
        "planner.virtual_force.rule".to_string(),
        toml::Value::String(rule.into()),
    )];
    let s = Scenario::from_toml_with(&text, &ov).expect("valid");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(
        matches!(outcome, skyform::sim::Outcome::Completed { .. }),
        "{rule}: {outcome:?}"
    );
    totals(&sum)
}

/// Tolerances: distances ±0.005 m and accelerations/offsets ±0.05 (the README prints two or
/// three digits); counts exact (a changed count is a changed behaviour).
#[test]
fn swarm_numbers_match_the_readme() {
    let close = |v: f64, want: f64, tol: f64, what: &str| {
        assert!((v - want).abs() <= tol, "{what}: {v}, README {want}");
    };
    let h = run("head-on");
    close(h.sphere, 1.16, 0.005, "head-on: closest to a sphere");
    close(h.agents, 1.53, 0.005, "head-on: closest two agents");
    assert_eq!(
        (h.stuck, h.used_vf),
        (0, 47),
        "head-on: stuck, used the virtual force"
    );
    close(h.gamma, 27.1, 0.05, "head-on: max Γ");
    close(h.final_offset, 13.2, 0.05, "head-on: largest final offset");
    close(h.worst_error, 0.017, 0.0005, "head-on: worst max |P − ξ_d|");
    let d = run("detour");
    close(d.sphere, 1.44, 0.005, "detour: closest to a sphere");
    close(d.agents, 1.59, 0.005, "detour: closest two agents");
    assert_eq!(
        (d.stuck, d.used_vf),
        (0, 171),
        "detour: stuck, used the virtual force"
    );
    close(d.gamma, 13.5, 0.05, "detour: max Γ");
    close(d.final_offset, 8.8, 0.05, "detour: largest final offset");
    close(d.worst_error, 0.30, 0.005, "detour: worst max |P − ξ_d|");
}
