//! Paper §4.3 and the planner's behaviour on small cases.

use crate::common::{scenario, simulate, HEAD_ON};
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;
use skyform::sim::{run, Observer, Outcome, SimError, StepView, World};

/// One agent flying along +y straight at a sphere of radius 10 centred on its path.
fn head_on(rule: &str, enabled: bool) -> (Outcome, RunSummary) {
    let text =
        format!("{HEAD_ON}[planner.virtual_force]\nenabled = {enabled}\nrule = \"{rule}\"\n");
    let s = Scenario::from_toml(&text).expect("valid");
    simulate(&s.variants[0].file)
}

#[test]
fn without_virtual_force_a_head_on_agent_is_stuck() {
    let (outcome, sum) = head_on("head-on", false);
    assert!(matches!(outcome, Outcome::Completed { .. }));
    let f = sum.agents[0].formation.as_ref().expect("planner metrics");
    assert!(f.stuck, "stall {} s", f.longest_stall);
    assert!(
        f.final_plan_offset > 50.0,
        "left behind: {} m",
        f.final_plan_offset
    );
    assert!(f.min_obstacle_surface_distance[0] > 0.0);
}

#[test]
fn head_on_rule_passes_the_obstacle_and_returns_to_the_reference() {
    let (outcome, sum) = head_on("head-on", true);
    assert!(matches!(outcome, Outcome::Completed { .. }));
    let f = sum.agents[0].formation.as_ref().expect("planner metrics");
    assert!(
        f.min_obstacle_center_distance[0] >= 10.0 - 0.05,
        "{:?}",
        f.min_obstacle_center_distance
    );
    assert!(
        f.final_plan_offset < 0.1,
        "back on the reference: {} m",
        f.final_plan_offset
    );
    // it gets round, but only after stalling in front of the sphere for longer than
    // stuck_time (measured 15.1 s), so the stuck flag is set: reported, not hidden
    assert!(
        f.stuck && f.longest_stall > 10.0 && f.longest_stall < 20.0,
        "stall {} s",
        f.longest_stall
    );
    let e_end = sum.agents[0].max_position_error_after_bound();
    assert!(e_end < 0.1, "tracking error {e_end}");
}

#[test]
fn detour_rule_also_passes_the_single_obstacle() {
    let (outcome, sum) = head_on("detour", true);
    assert!(matches!(outcome, Outcome::Completed { .. }));
    let f = sum.agents[0].formation.as_ref().expect("planner metrics");
    // no stall at all (measured 0 s)
    assert!(f.longest_stall < 1.0, "stall {} s", f.longest_stall);
    assert!(
        f.min_obstacle_center_distance[0] >= 10.0 - 0.05,
        "{:?}",
        f.min_obstacle_center_distance
    );
    assert!(f.final_plan_offset < 0.1, "{} m", f.final_plan_offset);
}

#[test]
fn paper_rule_on_a_head_on_approach_is_reported() {
    // The paper's trigger cannot fire while approaching head-on: the agent is stuck in
    // front of the sphere exactly as without a virtual force.
    let (_, sum) = head_on("paper", true);
    let f = sum.agents[0].formation.as_ref().expect("planner metrics");
    assert!(f.stuck);
    assert!(f.final_plan_offset > 50.0);
}

/// Two agents meeting head-on 0.3 m apart (shipped: the planner checks of docs/results.md).
const TWO_AGENTS: &str = include_str!("../scenarios/planner-two-agents.toml");

#[test]
fn two_agents_meeting_head_on_keep_their_distance() {
    // docs/results.md's row "two agents head-on, `head-on` rule" (the default is keep-right)
    let text = TWO_AGENTS.replace("[planner]", "[planner.virtual_force]\nrule = \"head-on\"");
    let s = Scenario::from_toml(&text).expect("valid");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let d = sum.agents[0]
        .formation
        .as_ref()
        .unwrap()
        .min_agent_distance
        .expect("they meet");
    // R_ς = 5 m; closest approach 2.08 m (docs/results.md), two decimals printed
    assert!((d - 2.08).abs() <= 0.005, "closest approach {d} m");
}

/// Records every agent's state bit for bit.
struct Trace(Vec<Vec<u64>>);

impl Observer for Trace {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if step.step.is_multiple_of(100) {
            for s in step.samples {
                let row: Vec<u64> = s
                    .kin
                    .position
                    .iter()
                    .chain(s.desired.p.iter())
                    .chain(s.tau.iter())
                    .map(|x| x.to_bits())
                    .collect();
                self.0.push(row);
            }
        }
        Ok(())
    }
}

#[test]
fn two_agents_meeting_head_on_with_the_detour_rule_pass_each_other() {
    let text = TWO_AGENTS.replace("[planner]", "[planner.virtual_force]\nrule = \"detour\"");
    let s = Scenario::from_toml(&text).expect("valid");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    for a in &sum.agents {
        let f = a.formation.as_ref().unwrap();
        let d = f.min_agent_distance.expect("they meet");
        // ι keeps right (ς × ẑ, opposite for the two): they swerve apart and get by
        assert!(d > 1.0, "closest approach {d} m");
        assert!(!f.stuck, "agent {} stalled {} s", a.agent, f.longest_stall);
        assert!(f.final_plan_offset < 0.1, "{}", f.final_plan_offset);
    }
}

#[test]
fn permuting_agents_gives_the_same_trajectories() {
    let swapped = r#"
[simulation]
duration = 60.0
[reference]
kind = "line"
start = [0.3, 20.0, 0.0]
velocity = [0.0, -1.0, 0.0]
[formation]
offsets = [[-0.3, 0.0, 0.0]]
references = [{ kind = "line", start = [0.3, -20.0, 0.0], velocity = [0.0, 1.0, 0.0] }]
[initial]
from_reference = true
[planner]
[collisions]
enabled = false
"#;
    let trace = |text: &str| {
        let s = Scenario::from_toml(text).expect("valid");
        let f = &s.variants[0].file;
        let mut w = World::new(f.world_setup());
        let mut t = Trace(Vec::new());
        run(&mut w, f.steps(), &mut [&mut t]).expect("runs");
        t.0
    };
    let a = trace(TWO_AGENTS);
    let b = trace(swapped);
    assert_eq!(a.len(), b.len());
    // agent 0 of one run is agent 1 of the other; the follower's start is the same point
    for (ra, rb) in a.chunks(2).zip(b.chunks(2)) {
        assert_eq!(ra[0], rb[1]);
        assert_eq!(ra[1], rb[0]);
    }
}

#[test]
fn robust_43_avoids_obstacles_and_tracks_the_plan() {
    let s = scenario("paper-4.3.toml");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let (mut worst_gamma, mut worst_stall) = (0.0f64, 0.0f64);
    for a in &sum.agents {
        let f = a.formation.as_ref().unwrap();
        // flown path never enters an obstacle sphere
        assert!(
            f.min_obstacle_surface_distance.iter().all(|d| *d > 0.0),
            "agent {}: {:?}",
            a.agent,
            f.min_obstacle_surface_distance
        );
        // back on the reference at the end
        assert!(
            f.final_plan_offset < 0.1,
            "agent {}: {}",
            a.agent,
            f.final_plan_offset
        );
        worst_gamma = worst_gamma.max(f.max_planned_acceleration);
        worst_stall = worst_stall.max(f.longest_stall);
        // Each agent stalls in front of its obstacle (measured 49 s) before it slides
        // around: the head-on trigger only fires while the agent still moves, and the
        // attraction, back once ι stops, pulls the plan to the sphere's front pole while
        // the reference is in the sphere's front half (docs/results.md; the detour rule
        // below is skyform's answer).
        assert!(f.stuck, "agent {} stall {}", a.agent, f.longest_stall);
    }
    // pinned (docs/results.md): worst planned acceleration 72.8 m/s² (±0.1 %), worst stall
    // 49.32 s (±0.05 s; the virtual-force angle ×3 moves it to 45.6 s)
    assert!((worst_gamma - 72.8).abs() < 0.08, "max Γ {worst_gamma}");
    assert!((worst_stall - 49.323).abs() < 0.05, "stall {worst_stall}");
    // The leader's tracking error after the transient, against the paper's 0.05 m.
    let leader = &sum.agents[0];
    let e = leader.max_position_error_after_bound();
    assert!(
        e < 0.05,
        "leader max |P - xi_d| after the bound: {e} m (paper: <= 0.05 m)"
    );
}

#[test]
fn faithful_43_failure_is_detected_by_the_metrics() {
    let s = scenario("paper-4.3-faithful.toml");
    let (outcome, sum) = simulate(&s.variants[0].file);
    // The `paper` rule lets the leader into its obstacle sphere, from where the capped
    // repulsion throws it out violently: the run diverges.
    let Outcome::Diverged(d) = outcome else {
        panic!("expected divergence, got {outcome:?}")
    };
    assert_eq!(d.agent, 0);
    let f = sum.agents[0].formation.as_ref().unwrap();
    assert!(
        f.min_obstacle_surface_distance[0] < 0.0,
        "entered the sphere: {:?}",
        f.min_obstacle_surface_distance
    );
    assert!(f.stuck);
}

#[test]
fn detour_43_gets_everybody_round_without_a_stall() {
    let s = scenario("paper-4.3-detour.toml");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    for a in &sum.agents {
        let f = a.formation.as_ref().unwrap();
        // planned and flown paths stay outside every sphere (measured 1.70 / 1.69 m)
        assert!(
            f.min_planned_surface_distance
                .iter()
                .chain(&f.min_obstacle_surface_distance)
                .all(|d| *d > 1.0),
            "agent {}: planned {:?}, flown {:?}",
            a.agent,
            f.min_planned_surface_distance,
            f.min_obstacle_surface_distance
        );
        // nobody stuck: the longest stall is the start-up (measured 0.8 s)
        assert!(
            !f.stuck && f.longest_stall < 2.0,
            "agent {}: stall {} s",
            a.agent,
            f.longest_stall
        );
        assert!(
            f.vf_steps > 10_000,
            "the detour is the virtual force's doing"
        );
        assert!(f.final_plan_offset < 0.1, "{}", f.final_plan_offset);
        // the planned acceleration stays below half a g (measured 4.43 m/s²)
        assert!(
            f.max_planned_acceleration < 4.9,
            "{}",
            f.max_planned_acceleration
        );
    }
    let leader = &sum.agents[0];
    let e = leader.max_position_error_after_bound();
    // measured 0.026 m against the paper's 0.05 m
    assert!(e <= 0.05, "leader max |P - xi_d| after the bound: {e} m");
}

/// The planner-check table of docs/results.md, pinned: (rule or "off", longest stall s, closest
/// approach to the sphere's centre m, final ‖ξ_d − ξ_r‖ m). Tolerances: stalls ±0.1 s
/// (the table prints one decimal; the virtual-force angle ×3 moves a stall by 3.7 s),
/// distances ±0.005 m (two decimals printed), offsets left behind ±0.5 m, offsets back on
/// the reference below 1e-9 m.
#[test]
fn planner_checks_match_the_results_table() {
    #[rustfmt::skip]
    let table: [(&str, bool, f64, f64, f64); 4] = [
        ("head-on", false, 98.8, 10.74, 101.0),
        ("paper", true, 98.8, 10.74, 101.0),
        ("head-on", true, 15.1, 11.21, 0.0),
        ("detour", true, 0.0, 11.52, 0.0),
    ];
    for (rule, enabled, stall, closest, offset) in table {
        let (_, sum) = head_on(rule, enabled);
        let f = sum.agents[0].formation.as_ref().expect("planner metrics");
        let case = format!("{rule} (enabled = {enabled})");
        assert!(
            (f.longest_stall - stall).abs() <= 0.1,
            "{case}: stall {}",
            f.longest_stall
        );
        let c = f.min_obstacle_center_distance[0];
        assert!((c - closest).abs() <= 0.005, "{case}: closest {c}");
        let tol = if offset == 0.0 { 1e-9 } else { 0.5 };
        assert!(
            (f.final_plan_offset - offset).abs() <= tol,
            "{case}: offset {}",
            f.final_plan_offset
        );
        if rule == "detour" {
            let g = f.max_planned_acceleration;
            assert!((g - 15.5).abs() <= 0.05, "{case}: max Γ {g}");
            let e = sum.agents[0].max_position_error_after_bound();
            assert!((e - 0.17).abs() <= 0.005, "{case}: max |P − ξ_d| {e}");
        }
    }
    // two agents head-on 0.3 m apart: closest approach per rule (two decimals printed)
    for (rule, want) in [("head-on", 2.08), ("detour", 2.21)] {
        let text = format!("{TWO_AGENTS}[planner.virtual_force]\nrule = \"{rule}\"\n");
        let s = Scenario::from_toml(&text).expect("valid");
        let (_, sum) = simulate(&s.variants[0].file);
        let d = sum.agents[0]
            .formation
            .as_ref()
            .unwrap()
            .min_agent_distance
            .expect("they meet");
        assert!((d - want).abs() <= 0.005, "{rule}: closest approach {d} m");
    }
}
