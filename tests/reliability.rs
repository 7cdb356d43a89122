//! Determinism, parallel = serial, every shipped scenario runs, and arbitrary scenario
//! text never panics the parser/validator.

use crate::common::scenario_path;
use proptest::prelude::*;
use skyform::scenario::Scenario;
use skyform::sim::{run, Observer, SimError, StepView, World};

/// Hashes every sample bit for bit.
struct Digest(u64);

impl Observer for Digest {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        for s in step.samples {
            for v in s
                .kin
                .position
                .iter()
                .chain(s.desired.p.iter())
                .chain(s.tau.iter())
                .chain([s.thrust, s.f_hat.z].iter())
            {
                self.0 = (self.0 ^ v.to_bits()).wrapping_mul(0x100_0000_01b3);
            }
        }
        Ok(())
    }
}

fn digest(text: &str, parallel: bool) -> u64 {
    let s = Scenario::from_toml(text).expect("valid");
    let f = &s.variants[0].file;
    let mut setup = f.world_setup();
    setup.parallel = parallel;
    let mut w = World::new(setup);
    let mut d = Digest(0xcbf2_9ce4_8422_2325);
    run(&mut w, f.steps(), &mut [&mut d]).expect("runs");
    d.0
}

const SWARM: &str = r#"
seed = 11
[simulation]
duration = 0.5
[reference]
kind = "line"
velocity = [0.0, 1.0, 0.0]
[initial]
from_reference = true
[formation.lattice]
count = [12, 1, 12]
spacing = 4.5
[planner]
[controller.estimator]
kind = "rbf"
[[disturbance]]
kind = "gust"
sigma = 0.5
tau = 1.0
[[obstacles]]
center = [20.0, 10.0, 20.0]
radius = 3.0
"#;

#[test]
fn parallel_and_serial_runs_are_identical() {
    // 144 agents: above the parallel threshold, neighbours interact, seeded gusts.
    let a = digest(SWARM, false);
    let b = digest(SWARM, true);
    let c = digest(SWARM, true);
    assert_eq!(a, b, "parallel differs from serial");
    assert_eq!(b, c, "two parallel runs differ");
    // the adaptive integrator carries no step size from one agent to the next
    let dp = SWARM.replace("duration = 0.5", "duration = 0.5\nintegrator = \"dopri5\"");
    let (d, e) = (digest(&dp, false), digest(&dp, true));
    assert_eq!(d, e, "dopri5: parallel differs from serial");
    assert_ne!(d, a, "dopri5 was used");
}

#[test]
fn gust_seed_changes_the_run_and_repeats_with_the_same_seed() {
    let other = SWARM.replace("seed = 11", "seed = 12");
    assert_eq!(digest(SWARM, true), digest(SWARM, true));
    assert_ne!(digest(SWARM, true), digest(&other, true));
}

#[test]
fn every_shipped_scenario_loads_and_runs_briefly() {
    let dir = scenario_path("");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("scenarios/") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).expect("readable");
        let s = Scenario::from_toml_with(
            &text,
            &[("simulation.duration".into(), toml::Value::Float(0.2))],
        )
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for v in &s.variants {
            let mut w = World::new(v.file.world_setup());
            let outcome = run(&mut w, v.file.steps(), &mut []).expect("runs");
            // diverging within 0.2 s is their measured result (docs/results.md): the faithful §4.1
            // setup (0.073 s), the PTSMC on a rigid body with 20 ms motor lag (0.094 s)
            let name = path.to_string_lossy();
            let early = name.contains("4.1-ptsmc-faithful")
                || (name.contains("rigid-4.1") && v.name == "rigid-lag")
                // FTSMC on the hummingbird airframe: 0.174 s (docs/flight.md)
                || (name.contains("flight-hummingbird") && v.name == "ftsmc");
            if early {
                assert!(
                    matches!(outcome, skyform::sim::Outcome::Diverged(_)),
                    "{} {}: {outcome:?}",
                    path.display(),
                    v.name
                );
            } else {
                assert!(
                    matches!(outcome, skyform::sim::Outcome::Completed { .. }),
                    "{} {}: {outcome:?}",
                    path.display(),
                    v.name
                );
                assert_eq!(w.steps(), 200, "{} {}", path.display(), v.name);
            }
        }
        n += 1;
    }
    assert!(n >= 7, "found {n} scenarios");
}

fn corpus() -> Vec<String> {
    let dir = scenario_path("");
    let mut v: Vec<String> = std::fs::read_dir(&dir)
        .expect("scenarios/")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().extension().and_then(|x| x.to_str()) == Some("toml"))
        .map(|e| std::fs::read_to_string(e.path()).expect("readable"))
        .collect();
    let fuzz = scenario_path("../tests/corpus");
    if let Ok(rd) = std::fs::read_dir(fuzz) {
        v.extend(
            rd.filter_map(|e| e.ok())
                .filter_map(|e| std::fs::read_to_string(e.path()).ok()),
        );
    }
    v.sort();
    v
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    /// Arbitrary text: always Ok or an error, never a panic.
    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        let _ = Scenario::from_toml(&text);
    }

    /// Shipped scenarios with a line deleted, duplicated, or a value replaced.
    #[test]
    fn mutated_scenarios_never_panic(k in 0usize..64, line in 0usize..200, op in 0u8..4,
                                     val in prop_oneof![Just("nan".to_string()), Just("-1".to_string()), Just("1e308".to_string()),
                                                        Just("0".to_string()), Just("\"x\"".to_string()), Just("[]".to_string()),
                                                        Just("{}".to_string()), Just("-inf".to_string()), Just("99999999999".to_string())]) {
        let c = corpus();
        let text = &c[k % c.len()];
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        if lines.is_empty() { return Ok(()); }
        let i = line % lines.len();
        match op {
            0 => { lines.remove(i); }
            1 => { let l = lines[i].clone(); lines.insert(i, l); }
            2 => if let Some((key, _)) = lines[i].split_once('=') { lines[i] = format!("{key}= {val}"); },
            _ => lines[i] = lines[i].chars().rev().collect(),
        }
        let mutated = lines.join("\n");
        if let Ok(s) = Scenario::from_toml(&mutated) {
            // A valid mutation must also build a world and step it without panicking
            // (a divergence is a result; only a panic fails).
            for v in &s.variants {
                if v.file.agent_offsets().len() <= 500 {
                    let mut w = World::new(v.file.world_setup());
                    let _ = run(&mut w, v.file.steps().min(20), &mut []);
                }
            }
        }
    }
}
