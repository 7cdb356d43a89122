//! Inter-agent encounters (docs/encounters.md): the metrics that see a deadlock and a
//! capture, on the head-on swap and the 90° crossing (`encounter-swap-2.toml`,
//! `encounter-cross-90.toml`), under each virtual-force rule.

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
    // both stall ≈ 59 s, 60 m behind, < 1 m apart; stuck = a stall > 10 s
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
        // the plans lock together and fly off side by side ≈ 1.1 m apart; the along-track
        // stall never fires (progress goes on), capture does (> 20 s away beyond 10 m)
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

#[test]
fn keep_right_passes_both_cases_and_the_cbf_baseline_deadlocks_the_swap() {
    for name in ["encounter-swap-2.toml", "encounter-cross-90.toml"] {
        let s = run_with(name, &rule("keep-right"));
        assert_eq!(s.avoidance_failure(), None, "{name}");
        assert_eq!(s.separation_violations(), 0, "{name}");
        let e = &s.encounters[0];
        // passed: the encounter closed; ≥ 1.3 m apart (measured 2.16 / 2.42 m)
        assert!(!e.open_at_end && e.closest > 1.3, "{name}: {e:?}");
    }
    // the CBF filter as published has no symmetry breaking: the exact swap stalls
    let s = run_with("encounter-swap-2.toml", &rule("cbf"));
    assert_eq!(s.deadlocked(), 2);
    assert_eq!(s.separation_violations(), 0, "but it keeps them apart");
}

type Agent = ([f64; 3], [f64; 3]);

fn two_agents(a: Agent, b: Agent) -> String {
    let v = |x: [f64; 3]| format!("[{:?}, {:?}, {:?}]", x[0], x[1], x[2]);
    format!(
        "[simulation]\nduration = 60.0\n[reference]\nkind = \"line\"\nstart = {}\nvelocity = {}\n\
         [formation]\noffsets = [[0.0, 0.0, 0.0]]\nreferences = [{{ kind = \"line\", start = {}, velocity = {} }}]\n\
         [initial]\nfrom_reference = true\n[planner]\n[planner.virtual_force]\nrule = \"keep-right\"\n",
        v(a.0),
        v(a.1),
        v(b.0),
        v(b.1)
    )
}

/// (stuck, captured, min distance, per-encounter delay) per agent, in the given order.
fn outcome(text: &str, order: [usize; 2]) -> Vec<(bool, bool, f64, f64)> {
    let s = Scenario::from_toml(text).expect("valid");
    let r = simulate(&s.variants[0].file).1;
    assert_eq!(r.encounters.len(), 1);
    order
        .iter()
        .map(|&i| {
            let f = r.agents[i].formation.as_ref().unwrap();
            let d = r.encounters[0].delay[i];
            (f.stuck, f.captured, f.min_agent_distance.unwrap(), d)
        })
        .collect()
}

fn close(a: &[(bool, bool, f64, f64)], b: &[(bool, bool, f64, f64)], tol: f64, what: &str) {
    for (x, y) in a.iter().zip(b) {
        assert_eq!((x.0, x.1), (y.0, y.1), "{what}: flags");
        assert!(
            (x.2 - y.2).abs() <= tol,
            "{what}: separation {x:?} vs {y:?}"
        );
        assert!(
            (x.3 - y.3).abs() <= 10.0 * tol,
            "{what}: delay {x:?} vs {y:?}"
        );
    }
}

#[test]
fn keep_right_does_not_depend_on_agent_order_rotation_about_z_or_a_horizontal_mirror() {
    // a 60° crossing with a 0.5 m height difference: no symmetry of its own
    let t = 60f64.to_radians();
    let a: Agent = ([-20.0, 0.0, 10.0], [1.0, 0.0, 0.0]);
    let b: Agent = (
        [-20.0 * t.cos(), -20.0 * t.sin(), 10.5],
        [t.cos(), t.sin(), 0.0],
    );
    let base = outcome(&two_agents(a, b), [0, 1]);
    assert!(!base[0].0 && !base[0].1 && base[0].2 > 1.0, "{base:?}");
    // agents relabelled: the same numbers, bit for bit (one neighbour each, no sum order)
    let swapped = outcome(&two_agents(b, a), [1, 0]);
    assert_eq!(base, swapped, "agent order");
    // rotated about z by 37° (and 90°): the planner is equivariant; the flown vehicle keeps
    // ψ_d = 0, so its attitude loop is not, and the flown distances differ by the PTSMC
    // limit cycle's few mm (docs/results.md: 2–6 mm per agent), hence 1 cm; passing on the other
    // side would differ by metres
    for deg in [37.0f64, 90.0] {
        let (c, s) = (deg.to_radians().cos(), deg.to_radians().sin());
        let rot = |x: [f64; 3]| [c * x[0] - s * x[1], s * x[0] + c * x[1], x[2]];
        let r = |g: Agent| (rot(g.0), rot(g.1));
        close(
            &base,
            &outcome(&two_agents(r(a), r(b)), [0, 1]),
            1e-2,
            &format!("rotated {deg}°"),
        );
    }
    // mirrored in the horizontal plane z = 10.25 (the upper agent becomes the lower one):
    // r̂ = ĥ × ẑ is equivariant under z → −z; gravity is not, hence the tolerance
    let m = |g: Agent| ([g.0[0], g.0[1], 20.5 - g.0[2]], [g.1[0], g.1[1], -g.1[2]]);
    close(
        &base,
        &outcome(&two_agents(m(a), m(b)), [0, 1]),
        1e-2,
        "mirrored z",
    );
    // a mirror in a vertical plane turns "pass on the right" into "pass on the left": the
    // convention is a handedness, so the mirrored scene is only equivalent to the original
    // flown with the opposite convention (docs/encounters.md); it is not asserted equal
}

#[test]
fn keep_right_passes_circle_and_sphere_swaps_without_deadlock_capture_or_violation() {
    // a subset of the shipped benchmark (docs/encounters.md runs all 27 cases): the
    // symmetric swaps where the paper's rules and the CBF baseline deadlock
    for (file, keep) in [
        ("encounter-circle.toml", &["n3", "n4", "n8"][..]),
        ("encounter-sphere.toml", &["n6"][..]),
    ] {
        let text = std::fs::read_to_string(scenario_path(file)).unwrap();
        let s = Scenario::from_toml_with(
            &text,
            &[(
                "planner.virtual_force.rule".into(),
                toml::Value::String("keep-right".into()),
            )],
        )
        .unwrap();
        for v in s
            .variants
            .iter()
            .filter(|v| keep.contains(&v.name.as_str()))
        {
            let r = simulate(&v.file).1;
            assert_eq!(r.status, "completed", "{file} {}", v.name);
            assert_eq!(r.avoidance_failure(), None, "{file} {}", v.name);
            assert_eq!(r.separation_violations(), 0, "{file} {}", v.name);
            assert!(
                r.encounters.iter().all(|e| !e.open_at_end),
                "{file} {}",
                v.name
            );
        }
    }
}

#[test]
fn random_encounter_draws_are_validated_with_the_field_and_range() {
    let text = std::fs::read_to_string(scenario_path("montecarlo-encounters.toml")).unwrap();
    for (path, value, field) in [
        (
            "montecarlo.encounter.speed",
            "[0.0, 2.0]",
            "montecarlo.encounter.speed",
        ),
        (
            "montecarlo.encounter.timing",
            "[-30.0, 1.0]",
            "montecarlo.encounter.meet_time",
        ),
        (
            "montecarlo.encounter.heading_deg",
            "[10.0, 10.0]",
            "montecarlo.encounter.heading_deg",
        ),
    ] {
        let v: toml::Value = toml::from_str(&format!("x = {value}")).unwrap();
        let e = Scenario::from_toml_with(&text, &[(path.into(), v["x"].clone())])
            .err()
            .unwrap_or_else(|| panic!("{path} = {value} accepted"));
        assert!(e.to_string().contains(field), "{path}: {e}");
    }
}

#[test]
fn keep_right_passes_150_random_encounters() {
    // the release certificate of docs/encounters.md, small: 150 draws of the shipped
    // random-encounter scenario (seed 1) under keep-right; the 1 000-draw figures are in
    // the docs. Every sample must pass; most must be real encounters (closer than R_ς).
    let (close, failed, _) = random_keep_right(&[]);
    assert!(failed.is_empty(), "{failed:?}");
    assert!(close > 120, "only {close} of 150 draws came within 5 m");
}

/// The radio-grade link of docs/scenarios.md.
const RADIO: [(&str, f64); 5] = [
    ("communication.rate", 10.0),
    ("communication.latency", 0.1),
    ("communication.jitter", 0.02),
    ("communication.loss", 0.2),
    ("communication.range", 30.0),
];

/// The first 150 draws of montecarlo-encounters.toml under keep-right with `sets`: how
/// many came within 5 m, the failed ones, and every draw's closest separation.
fn random_keep_right(
    sets: &[(&str, f64)],
) -> (
    usize,
    Vec<(u64, skyform::montecarlo::Avoidance)>,
    Vec<Option<f64>>,
) {
    use skyform::montecarlo::{checked_draw, fly, spec_for, Drawer};
    let text = std::fs::read_to_string(scenario_path("montecarlo-encounters.toml")).unwrap();
    let ov: Vec<(String, toml::Value)> = sets
        .iter()
        .map(|(k, v)| (k.to_string(), (*v).into()))
        .collect();
    let s = Scenario::from_toml_with(&text, &ov).unwrap();
    let spec = spec_for(&s, None, None).unwrap();
    let v = s.variants.iter().find(|v| v.name == "keep-right").unwrap();
    let drawer = Drawer::new(&spec, &v.file);
    let (mut close, mut failed, mut closest) = (0, Vec::new(), Vec::new());
    for i in 0..150 {
        let (_, file) = checked_draw(&drawer, &v.name, spec.seed, i).unwrap();
        let flight = fly(&file, spec.yardstick.resolve(&s), &mut []).unwrap();
        let a = flight.avoidance.expect("a planner");
        close += usize::from(a.min_separation.is_some_and(|d| d < 5.0));
        closest.push(a.min_separation);
        if !flight.passed() {
            failed.push((i, a));
        }
    }
    (close, failed, closest)
}

#[test]
fn keep_right_passes_150_random_encounters_on_a_radio_grade_link() {
    // docs/encounters.md: 1 000 of 1 000 pass on the radio-grade link (10 Hz, 100 ± 20 ms,
    // 20 % loss, 30 m); asserted on the first 150, which the link does change
    let (close, failed, radio) = random_keep_right(&RADIO);
    assert!(failed.is_empty(), "{failed:?}");
    assert!(close > 120, "only {close} of 150 draws came within 5 m");
    let (_, _, ideal) = random_keep_right(&[]);
    let moved = radio
        .iter()
        .zip(&ideal)
        .filter(|(r, i)| match (r, i) {
            (Some(r), Some(i)) => (r - i).abs() > 1e-3,
            _ => false,
        })
        .count();
    assert!(
        moved > 100,
        "the link moved the closest approach in only {moved} of 150 draws"
    );
}

/// The failures of the encounter table need symmetry: near head-on swaps drawn from
/// `montecarlo-encounters-head-on.toml` with every drawn width shrunk to `w` (heading
/// jitter ±w deg, timing ±w s, altitude ±w m, speed 1 ± w m/s; agent 0's heading any).
/// Measured over 100 draws (docs/encounters.md): the head-on rule deadlocks in 100 % at
/// w = 1e-7, 32 % at 1e-6 and none from 1e-5; keep-right, detour, CBF and the paper's
/// rule in none at any width. Asserted on 20 draws (seed 1): head-on ≥ 18 at 1e-7 and
/// 0 at 1e-4, the others 0 at both.
#[test]
fn near_exact_head_on_swaps_deadlock_the_head_on_rule_and_no_other() {
    use skyform::montecarlo::{checked_draw, fly, spec_for, Drawer};
    let text =
        std::fs::read_to_string(scenario_path("montecarlo-encounters-head-on.toml")).unwrap();
    let pair = |lo: f64, hi: f64| toml::Value::Array(vec![lo.into(), hi.into()]);
    for (w, head_on_at_least, head_on_at_most) in [(1e-7, 18, 20), (1e-4, 0, 0)] {
        let sets = vec![
            (
                "montecarlo.encounter.ring_jitter_deg".to_string(),
                pair(-w, w),
            ),
            ("montecarlo.encounter.timing".to_string(), pair(-w, w)),
            ("montecarlo.encounter.altitude".to_string(), pair(-w, w)),
            (
                "montecarlo.encounter.speed".to_string(),
                pair(1.0 - w, 1.0 + w),
            ),
        ];
        let s = Scenario::from_toml_with(&text, &sets).unwrap();
        let spec = spec_for(&s, None, None).unwrap();
        for v in &s.variants {
            let drawer = Drawer::new(&spec, &v.file);
            let failed = (0..20)
                .filter(|&i| {
                    let (_, file) = checked_draw(&drawer, &v.name, spec.seed, i).unwrap();
                    !fly(&file, spec.yardstick.resolve(&s), &mut [])
                        .unwrap()
                        .passed()
                })
                .count();
            let (lo, hi) = match v.name.as_str() {
                "head-on" => (head_on_at_least, head_on_at_most),
                _ => (0, 0),
            };
            assert!(
                (lo..=hi).contains(&failed),
                "w = {w}: {} failed {failed} of 20, expected {lo}..={hi}",
                v.name
            );
        }
    }
}

#[test]
fn keep_right_fades_its_obstacle_slide_behind_a_sphere_so_the_plan_does_not_chatter() {
    // swarm-1000's agent 495 alone: its reference runs through a sphere's centre (1 m
    // below it); the plan slides under, then waits on the far side, where ς_o ∥ the travel.
    // `detour`'s unit slide direction flips sign there as the plan crosses the axis, so Γ
    // chatters by ±‖ς_o‖ and the vehicle cannot follow (measured 0.088 m); K4's fade
    // (docs/encounters.md) takes the slide to zero on that side (measured 0.0064 m, the
    // PTSMC limit cycle's level: `head-on` gives 0.0073 m on the same case)
    let text = |slide: &str| {
        format!(
            "[simulation]\nduration = 20.0\n[reference]\nkind = \"line\"\n\
             start = [30.0, 64.0, 24.0]\nvelocity = [0.0, 1.0, 0.0]\n\
             [initial]\nfrom_reference = true\n\
             [planner.virtual_force]\nrule = \"keep-right\"\nobstacle = \"{slide}\"\n\
             [controller.estimator]\nkind = \"rbf\"\n\
             [[disturbance]]\nkind = \"constant\"\nvalue = 1.0\n\
             [[obstacles]]\ncenter = [30.0, 80.0, 25.0]\nradius = 8.0\n"
        )
    };
    let worst = |slide: &str| {
        let s = Scenario::from_toml(&text(slide)).expect("valid");
        let r = simulate(&s.variants[0].file).1;
        assert_eq!(r.avoidance_failure(), None, "{slide}");
        let f = r.agents[0].formation.as_ref().unwrap();
        assert!(f.min_planned_surface_distance[0] > 1.0, "{slide}: {f:?}");
        let e = r.agents[0]
            .position
            .iter()
            .map(|p| p.max_abs_after_bound)
            .fold(0.0, f64::max);
        (e, f.max_planned_acceleration)
    };
    let (fade, detour) = (worst("fade"), worst("detour"));
    assert!(fade.0 < 0.01, "fade: max |P − ξ_d| {} m", fade.0);
    assert!(detour.0 > 0.05, "detour slide: {} m", detour.0);
    // the chatter shows in Γ too: measured 2.0 (the start) vs 11.0 m/s²
    assert!(
        fade.1 < 3.0 && detour.1 > 8.0,
        "max ‖Γ‖ {fade:?} {detour:?}"
    );
}

#[test]
fn keep_right_flies_paper_43_no_worse_than_head_on() {
    // the default rule does not make §4.3 worse. The shipped file under both rules (no
    // attraction limit), docs/results.md's numbers (two or three digits printed:
    // distances ±0.0005 m, Γ ±0.005 m/s², errors ±5e-6 m)
    let fly = |r: &str| {
        let s = run_with("paper-4.3.toml", &rule(r));
        assert_eq!(s.status, "completed", "{r}");
        let f: Vec<_> = s
            .agents
            .iter()
            .map(|a| a.formation.clone().unwrap())
            .collect();
        let stall = f.iter().map(|x| x.longest_stall).fold(0.0, f64::max);
        let sphere = f
            .iter()
            .flat_map(|x| x.min_obstacle_surface_distance.clone())
            .fold(f64::INFINITY, f64::min);
        let gamma = f
            .iter()
            .map(|x| x.max_planned_acceleration)
            .fold(0.0, f64::max);
        let err = s
            .agents
            .iter()
            .map(|a| a.max_position_error_after_bound())
            .fold(0.0, f64::max);
        let back = f.iter().map(|x| x.final_plan_offset).fold(0.0, f64::max);
        (
            s.deadlocked(),
            s.captured(),
            stall,
            sphere,
            gamma,
            err,
            back,
        )
    };
    let k = fly("keep-right");
    let h = fly("head-on");
    let near = |v: f64, want: f64, tol: f64, what: &str| {
        assert!(
            (v - want).abs() <= tol,
            "{what}: {v}, docs/results.md {want}"
        );
    };
    assert_eq!((k.0, k.1), (0, 0), "keep-right: deadlocks, captures");
    near(k.2, 0.797, 0.0005, "keep-right: longest stall");
    near(k.3, 0.885, 0.0005, "keep-right: closest to a sphere");
    near(k.4, 3.87, 0.005, "keep-right: max Γ");
    near(k.5, 0.00893, 5e-6, "keep-right: worst max |P − ξ_d|");
    assert!(k.6 < 1e-6, "keep-right returns to its reference: {} m", k.6);
    assert_eq!(h.0, 3, "head-on: all three agents stuck");
    near(h.2, 49.3, 0.05, "head-on: longest stall");
    near(h.3, 0.802, 0.0005, "head-on: closest to a sphere");
    near(h.4, 72.8, 0.05, "head-on: max Γ");
    near(h.5, 0.0183, 5e-5, "head-on: worst max |P − ξ_d|");
    // not worse on any of them
    assert!(k.2 <= h.2 && k.3 >= h.3 && k.4 <= h.4 && k.5 <= h.5 && k.6 < 0.1);
}

#[test]
fn the_deadlock_and_capture_cases_pass_with_the_default_rule() {
    // the head-on swap and the 90° crossing as shipped, no rule set: the default
    // (keep-right) neither deadlocks nor is captured, and the pair passes (the encounter
    // closes); under `head-on` the first deadlocks and the second is captured (tests
    // above)
    for name in ["encounter-swap-2.toml", "encounter-cross-90.toml"] {
        let s = run_with(name, &[]);
        assert_eq!((s.deadlocked(), s.captured()), (0, 0), "{name}");
        assert_eq!(s.separation_violations(), 0, "{name}");
        assert!(
            s.encounters
                .iter()
                .all(|e| !e.open_at_end && e.closest > 1.3),
            "{name}: {:?}",
            s.encounters
        );
    }
}

/// `n` agents on straight references (start, velocity), keep-right (the default), 60 s.
fn agents(refs: &[Agent]) -> String {
    let v = |x: [f64; 3]| format!("[{:?}, {:?}, {:?}]", x[0], x[1], x[2]);
    let rest: Vec<String> = refs[1..]
        .iter()
        .map(|r| {
            format!(
                "{{ kind = \"line\", start = {}, velocity = {} }}",
                v(r.0),
                v(r.1)
            )
        })
        .collect();
    format!(
        "[simulation]\nduration = 60.0\n[reference]\nkind = \"line\"\nstart = {}\nvelocity = {}\n\
         [formation]\noffsets = [{}]\nreferences = [{}]\n[initial]\nfrom_reference = true\n[planner]\n",
        v(refs[0].0),
        v(refs[0].1),
        vec!["[0.0, 0.0, 0.0]"; refs.len() - 1].join(", "),
        rest.join(", ")
    )
}

/// Per agent (stuck, captured, closest neighbour, longest stall), sorted (labels dropped),
/// and the run's closest separation.
fn metrics_of(refs: &[Agent]) -> (Vec<(bool, bool, f64, f64)>, f64) {
    let s = Scenario::from_toml(&agents(refs)).expect("valid");
    let r = simulate(&s.variants[0].file).1;
    assert_eq!(r.avoidance_failure(), None);
    let mut m: Vec<(bool, bool, f64, f64)> = r
        .agents
        .iter()
        .map(|a| {
            let f = a.formation.as_ref().unwrap();
            (
                f.stuck,
                f.captured,
                f.min_agent_distance.unwrap(),
                f.longest_stall,
            )
        })
        .collect();
    m.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let closest = m.iter().map(|x| x.2).fold(f64::INFINITY, f64::min);
    (m, closest)
}

#[test]
fn mirror_symmetric_scenes_give_the_same_metrics_and_an_asymmetric_one_shows_the_handedness() {
    let mirror_y = |g: &Agent| ([g.0[0], -g.0[1], g.0[2]], [g.1[0], -g.1[1], g.1[2]]);
    let mirror_x = |g: &Agent| ([-g.0[0], g.0[1], g.0[2]], [-g.1[0], g.1[1], g.1[2]]);
    let circle = |n: usize| -> Vec<Agent> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                let (c, s) = (t.cos(), t.sin());
                ([20.0 * c, 20.0 * s, 10.0], [-c, -s, 0.0])
            })
            .collect()
    };
    // mirror-symmetric scenes: the mirror maps the scene onto itself with the agents
    // relabelled (the head-on swap under x → −x: the two agents trade places; circles
    // under y → −y: agent k becomes agent n − k), so keep-right's handedness cannot show
    // and the metrics agree: the flags exactly, distances to 5 mm (the mirrored
    // coordinates differ from the relabelled ones in the last bits, sin(−θ) vs sin(2π − θ),
    // and the crowd at the centre amplifies that: measured 0.6 mm for N = 4, the PTSMC
    // limit cycle's scale; passing on the other side would differ by metres)
    let swap: Vec<Agent> = vec![
        ([-20.0, 0.0, 10.0], [1.0, 0.0, 0.0]),
        ([20.0, 0.0, 10.0], [-1.0, 0.0, 0.0]),
    ];
    let cases: Vec<(&str, Vec<Agent>, Vec<Agent>)> = vec![
        (
            "swap, x → −x",
            swap.clone(),
            swap.iter().map(mirror_x).collect(),
        ),
        (
            "circle 3, y → −y",
            circle(3),
            circle(3).iter().map(mirror_y).collect(),
        ),
        (
            "circle 4, y → −y",
            circle(4),
            circle(4).iter().map(mirror_y).collect(),
        ),
    ];
    for (what, scene, mirrored) in cases {
        let (a, da) = metrics_of(&scene);
        let (b, db) = metrics_of(&mirrored);
        assert!(da > 1.0, "{what}: they pass ({da} m)");
        for (x, y) in a.iter().zip(&b) {
            assert_eq!((x.0, x.1), (y.0, y.1), "{what}");
            assert!(
                (x.2 - y.2).abs() < 5e-3 && (x.3 - y.3).abs() < 0.1,
                "{what}: {x:?} {y:?}"
            );
        }
        assert!((da - db).abs() < 5e-3, "{what}: {da} vs {db}");
    }
    // an asymmetric scene: head-on with the second path 0.5 m to the first agent's left.
    // Passing on the right widens that offset; the mirror image (0.5 m to the right) makes
    // the pair cross over to pass on the right, so it passes closer. Both pass; the
    // mirrored scene flies like the original would under a pass-on-the-left convention
    // (not implemented), not like the original (docs/encounters.md)
    let left: Vec<Agent> = vec![
        ([-20.0, 0.0, 10.0], [1.0, 0.0, 0.0]),
        ([20.0, 0.5, 10.0], [-1.0, 0.0, 0.0]),
    ];
    let (_, d_left) = metrics_of(&left);
    let (_, d_right) = metrics_of(&left.iter().map(mirror_y).collect::<Vec<_>>());
    assert!(
        d_left > d_right + 0.1,
        "offset to the left {d_left} m, mirrored {d_right} m"
    );
}
