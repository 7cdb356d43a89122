//! Inter-agent encounters (issue 18): the metrics that see a deadlock and a capture, on
//! the two cases of the issue, under each virtual-force rule.

use crate::common::{scenario_path, simulate};
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;

/// Runs a shipped scenario with `--set` assignments.
pub fn run_with(name: &str, sets: &[(&str, toml::Value)]) -> RunSummary {
    let text = std::fs::read_to_string(scenario_path(name)).expect("shipped scenario");
    let sets: Vec<(String, toml::Value)> = sets
        .iter()
        .map(|(p, v)| (p.to_string(), v.clone()))
        .collect();
    let s = Scenario::from_toml_with(&text, &sets).expect("valid");
    simulate(&s.variants[0].file).1
}

fn rule(r: &str) -> Vec<(&'static str, toml::Value)> {
    vec![("planner.virtual_force.rule", toml::Value::String(r.into()))]
}

#[test]
fn head_on_swap_deadlocks_with_the_head_on_rule_and_is_flagged() {
    let s = run_with("encounter-swap-2.toml", &rule("head-on"));
    assert_eq!(s.status, "completed");
    // issue 18: both stall ≈ 59 s, 60 m behind, < 1 m apart; stuck = a stall > 10 s
    assert_eq!(s.deadlocked(), 2, "both agents stuck");
    let f = s.agents[0].formation.as_ref().unwrap();
    assert!(f.longest_stall > 50.0, "stall {}", f.longest_stall);
    assert!(f.final_delay > 50.0, "plan {} s behind", f.final_delay);
    assert!(s.avoidance_failure().unwrap().contains("deadlock"));
    // one encounter of agents 0 and 1, still open at the end, closest < 1 m
    assert_eq!(s.encounters.len(), 1, "{:?}", s.encounters);
    let e = &s.encounters[0];
    assert!(
        e.agents == [0, 1] && e.open_at_end && e.closest < 1.0,
        "{e:?}"
    );
    // the paper's safety distance: 2 (0.21 m arm + 0.127 m propeller)
    assert!((s.safety_distance.unwrap() - 0.674).abs() < 1e-12);
}

#[test]
fn head_on_swap_passes_with_the_paper_and_detour_rules() {
    for r in ["paper", "detour"] {
        let s = run_with("encounter-swap-2.toml", &rule(r));
        assert_eq!(s.avoidance_failure(), None, "{r}");
        assert_eq!(s.separation_violations(), 0, "{r}");
        // they passed: the encounter closed before the end, delays below 10 s
        let e = &s.encounters[0];
        assert!(
            !e.open_at_end && e.delay.iter().all(|d| d.abs() < 10.0),
            "{r}: {e:?}"
        );
    }
}

#[test]
fn crossing_at_90_degrees_is_captured_with_every_paper_rule_and_detour() {
    for r in ["paper", "head-on", "detour"] {
        let s = run_with("encounter-cross-90.toml", &rule(r));
        // issue 18: the plans lock together and fly off side by side ≈ 1.1 m apart; the
        // along-track stall never fires (progress goes on), capture does (> 20 s away
        // beyond 10 m)
        assert_eq!(s.deadlocked(), 0, "{r}: not a stall");
        assert_eq!(s.captured(), 2, "{r}: both captured");
        let f = s.agents[1].formation.as_ref().unwrap();
        assert!(
            f.capture_duration > 20.0 && f.final_plan_offset > 20.0,
            "{r}: {f:?}"
        );
        assert!(s.avoidance_failure().unwrap().contains("capture"), "{r}");
        let e = &s.encounters[0];
        assert!(e.open_at_end && e.closest < 1.5, "{r}: {e:?}");
    }
}
