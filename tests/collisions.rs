//! Collisions (`[collisions]`, docs/model.md §14): contact times against hand
//! computations, crashes that leave the others flying, recorded contacts, bad input.

use crate::common::simulate;
use skyform::scenario::{Scenario, ScenarioFile};
use skyform::sim::contact::Other;
use skyform::sim::Outcome;

fn file(toml: &str) -> ScenarioFile {
    Scenario::from_toml(toml).expect("valid scenario").variants[0]
        .file
        .clone()
}

/// Agents 0 and 1 fly head-on along x at z = 10 m, 1 m/s each, from x = ∓20 m; agent 2
/// hovers 30 m away. Paper vehicle (r_b = arm + propeller radius = 0.21 + 0.127 m).
const HEAD_ON_PAIR: &str = r#"
[simulation]
duration = 25.0
[reference]
kind = "line"
start = [-20.0, 0.0, 10.0]
velocity = [1.0, 0.0, 0.0]
[initial]
from_reference = true
[formation]
offsets = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
references = [
  { kind = "line", start = [20.0, 0.0, 10.0], velocity = [-1.0, 0.0, 0.0] },
  { kind = "line", start = [0.0, 30.0, 10.0], velocity = [0.0, 0.0, 0.0] },
]
"#;

#[test]
fn a_head_on_pair_crashes_when_the_bodies_touch_and_the_third_agent_flies_on() {
    let f = file(HEAD_ON_PAIR);
    let r_b = 0.21 + 0.127;
    assert_eq!(f.body_radius(), r_b);
    let (outcome, s) = simulate(&f);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let c = s.collisions.as_ref().expect("collisions are on by default");
    assert_eq!(c.contacts.len(), 1, "{:?}", c.contacts);
    assert_eq!(c.crashed, 2);
    let k = c.contacts[0];
    assert_eq!((k.agent, k.with), (0, Other::Agent(1)));
    // by hand: the references close at 2 m/s from 40 m apart and the bodies touch at
    // 2 r_b, so t = (40 − 2 r_b) / 2 = 19.663 s; the flown positions differ from the
    // references by at most the tracking errors e₀, e₁ along x, which shift the
    // contact by at most (e₀ + e₁) / 2 m/s
    let hand = (40.0 - 2.0 * r_b) / 2.0;
    let e = |a: usize| s.agents[a].position[0].max_abs_after_bound;
    let slack = (e(0) + e(1)) / 2.0;
    assert!(slack < 0.01, "tracking errors {} {}", e(0), e(1));
    assert!(
        (k.t - hand).abs() <= slack,
        "contact at {} s, hand {hand} s ± {slack} s",
        k.t
    );
    assert!((k.relative_speed - 2.0).abs() < 0.2, "{}", k.relative_speed);
    assert_eq!(s.agents[0].crash, Some(k));
    assert_eq!(s.agents[1].crash, Some(k));
    assert_eq!(s.agents[2].crash, None, "the hovering agent flies on");
    assert_eq!(s.crashes(), 2);
}

#[test]
fn recorded_contacts_leave_everyone_flying_and_count_each_touch_once() {
    let f = file(&format!(
        "{HEAD_ON_PAIR}\n[collisions]\non_contact = \"record\"\n"
    ));
    let (outcome, s) = simulate(&f);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let c = s.collisions.as_ref().expect("on");
    // the two pass through each other: one touch, about 2 r_b / 2 m/s = 0.34 s long
    assert_eq!(c.contacts.len(), 1, "{:?}", c.contacts);
    assert_eq!(c.crashed, 0);
    assert!(s.agents.iter().all(|a| a.crash.is_none()));
}

#[test]
fn switched_off_the_bodies_pass_through_each_other_unreported() {
    let f = file(&format!("{HEAD_ON_PAIR}\n[collisions]\nenabled = false\n"));
    let (_, s) = simulate(&f);
    assert!(s.collisions.is_none());
    assert_eq!(s.crashes(), 0);
}

#[test]
fn a_descent_hits_the_ground_when_the_body_reaches_it() {
    // down at 0.5 m/s from z = 5 m onto the ground at z = 1 m, r_b = 0.3 m: by hand the
    // body touches at z = 1.3 m, t = (5 − 1.3) / 0.5 = 7.4 s
    let f = file(
        "[simulation]\nduration = 10.0\n[reference]\nkind = \"line\"\nstart = [0.0, 0.0, 5.0]\n\
         velocity = [0.0, 0.0, -0.5]\n[initial]\nfrom_reference = true\n[world]\nground = 1.0\n\
         [collisions]\nbody_radius = 0.3\n",
    );
    let (_, s) = simulate(&f);
    let c = s.collisions.as_ref().expect("on");
    assert_eq!(c.contacts.len(), 1, "{:?}", c.contacts);
    let k = c.contacts[0];
    assert_eq!((k.agent, k.with), (0, Other::Ground));
    let slack = s.agents[0].position[2].max_abs_after_bound / 0.5;
    assert!(slack < 0.02, "{slack}");
    assert!((k.t - 7.4).abs() <= slack, "contact at {} s", k.t);
    assert_eq!(c.crashed, 1);
}

#[test]
fn bad_collision_input_names_the_field() {
    let err = |toml: &str| Scenario::from_toml(toml).unwrap_err().to_string();
    let e = err("[collisions]\nbody_radius = -0.1\n");
    assert!(e.contains("collisions.body_radius"), "{e}");
    let e = err("[collisions]\non_contact = \"bounce\"\n");
    assert!(e.contains("collisions.on_contact"), "{e}");
    // the paper's start at the origin with its body under the ground at z = 0
    let e = err("[world]\nground = 0.0\n");
    assert!(e.contains("world.ground") && e.contains("agent 0"), "{e}");
    let e = err("[world]\nground = inf\n");
    assert!(e.contains("world.ground"), "{e}");
    // allowed when collisions are off
    assert!(Scenario::from_toml("[world]\nground = 0.0\n[collisions]\nenabled = false\n").is_ok());
}

/// Random encounters through one point at one time (±0.05 s, ±0.05 m), collisions on:
/// without repulsion or virtual force the bodies always meet, with keep-right never.
const CRASHING_ENCOUNTERS: &str = r#"
[simulation]
duration = 40.0
[reference]
kind = "line"
start = [-20.0, 0.0, 10.0]
velocity = [1.0, 0.0, 0.0]
[formation]
offsets = [[0.0, 0.0, 0.0]]
references = [{ kind = "line", start = [0.0, -20.0, 10.0], velocity = [0.0, 1.0, 0.0] }]
[initial]
from_reference = true
[planner]
[montecarlo]
samples = 16
seed = 3
bins = 1
[montecarlo.encounter]
point = [0.0, 0.0, 10.0]
meet_time = 20.0
heading_deg = [0.0, 360.0]
speed = [0.5, 2.0]
timing = [-0.05, 0.05]
altitude = [-0.05, 0.05]
[collisions]
on_contact = "crash"
[[variants]]
name = "none"
[variants.planner]
k_rep = 0.0
[variants.planner.virtual_force]
enabled = false
[[variants]]
name = "keep-right"
"#;

#[test]
fn a_monte_carlo_of_meeting_pairs_counts_every_crash_without_avoidance_and_none_with_it() {
    use crate::cli::{skyform, text};
    let dir = tempfile::tempdir().expect("tempdir");
    let sc = dir.path().join("meet.toml");
    std::fs::write(&sc, CRASHING_ENCOUNTERS).unwrap();
    let out = dir.path().join("mc");
    let o = skyform(
        &[
            "montecarlo",
            sc.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ],
        dir.path(),
    );
    // exit 3: a variant below its target is a result, not an error
    assert!(matches!(o.status.code(), Some(0 | 3)), "{}", text(&o));
    let json = |v: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(v).join("montecarlo.json")).unwrap())
            .unwrap()
    };
    // by hand: each agent passes the point within 0.05 s of the other, at ≤ 2 m/s and within
    // 0.1 m of its height, so the reference bodies come within √(0.2² + 0.1²) = 0.224 m,
    // below 2 r_b = 0.674 m even with the cm tracking errors: all 16 crash without avoidance
    let none = json("none");
    assert_eq!(none["crashed"], 16, "{none}");
    assert_eq!(
        (none["completed"].as_u64(), none["lost"].as_u64()),
        (Some(0), Some(0))
    );
    assert_eq!(none["within_bound"], 0);
    assert_eq!(none["encounters"]["crash"]["count"], 16);
    assert_eq!(none["encounters"]["passed"]["count"], 0);
    let csv = std::fs::read_to_string(out.join("none").join("samples.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (status, crashed) = (
        header.iter().position(|c| *c == "status").unwrap(),
        header.iter().position(|c| *c == "crashed").unwrap(),
    );
    for l in lines {
        let cells: Vec<&str> = l.split(',').collect();
        assert_eq!((cells[status], cells[crashed]), ("crashed", "2"), "{l}");
    }
    // keep-right on the same draws: no crash
    let kr = json("keep-right");
    assert_eq!(kr["crashed"], 0, "{kr}");
    assert_eq!(kr["encounters"]["crash"]["count"], 0);
}

#[test]
fn a_run_with_a_crash_has_status_crashed() {
    let f = file(HEAD_ON_PAIR);
    let (_, s) = simulate(&f);
    assert_eq!(s.status, "crashed");
    // recorded contacts do not crash anyone: the run completes
    let f = file(&format!(
        "{HEAD_ON_PAIR}\n[collisions]\non_contact = \"record\"\n"
    ));
    let (_, s) = simulate(&f);
    assert_eq!(s.status, "completed");
}
