//! The swarm numbers of docs/results.md (`scenarios/swarm-1000.toml`, 1 000 agents, 30 s),
//! pinned: the default `keep-right` rule and `head-on`. The heaviest
//! test (≈ 1 min of CPU per run).

use crate::common::{scenario_path, simulate};
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;

struct Totals {
    sphere: f64,
    agents: f64,
    stuck: usize,
    captured: usize,
    violations: usize,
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
        captured: f.iter().filter(|x| x.captured).count(),
        violations: f.iter().filter(|x| x.separation_violation).count(),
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

/// The shipped file with `rule` set, or as shipped (the default rule) for `None`.
fn run(rule: Option<&str>) -> Totals {
    let text = std::fs::read_to_string(scenario_path("swarm-1000.toml")).expect("shipped");
    let ov: Vec<(String, toml::Value)> = rule
        .iter()
        .map(|r| {
            (
                "planner.virtual_force.rule".to_string(),
                toml::Value::String(r.to_string()),
            )
        })
        .collect();
    let s = Scenario::from_toml_with(&text, &ov).expect("valid");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(
        matches!(outcome, skyform::sim::Outcome::Completed { .. }),
        "{rule:?}: {outcome:?}"
    );
    totals(&sum)
}

/// Tolerances: distances ±0.005 m and accelerations/offsets ±0.05 (docs/results.md prints
/// two or three digits); counts exact (a changed count is a changed behaviour).
#[test]
fn swarm_numbers_match_the_results_table() {
    let close = |v: f64, want: f64, tol: f64, what: &str| {
        assert!(
            (v - want).abs() <= tol,
            "{what}: {v}, docs/results.md {want}"
        );
    };
    // the default: keep-right (docs/encounters.md: not worse than head-on on any of these)
    let k = run(None);
    close(k.sphere, 1.61, 0.005, "keep-right: closest to a sphere");
    close(k.agents, 2.14, 0.005, "keep-right: closest two agents");
    assert_eq!(
        (k.stuck, k.captured, k.violations, k.used_vf),
        (0, 0, 0, 171),
        "keep-right: stuck, captured, separation violations, used the virtual force"
    );
    close(k.gamma, 3.38, 0.05, "keep-right: max Γ");
    close(
        k.final_offset,
        9.25,
        0.05,
        "keep-right: largest final offset",
    );
    close(
        k.worst_error,
        0.0102,
        0.0005,
        "keep-right: worst max |P − ξ_d|",
    );
    let h = run(Some("head-on"));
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
}
