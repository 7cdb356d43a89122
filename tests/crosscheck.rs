//! A pure-Python transliteration of skyform's single-agent loop
//! (`benches/python/ptsmc_single.py`, a port of the Rust that shares its readings of
//! docs/model.md; the independent cross-check is tests/python/test_independent.py) must land
//! on the same state as skyform.

use skyform::scenario::Scenario;
use skyform::sim::{run, Observer, SimError, StepView, World};
use std::process::Command;

struct Last([f64; 3]);

impl Observer for Last {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let p = step.samples[0].kin.position;
        self.0 = [p.x, p.y, p.z];
        Ok(())
    }
}

/// Runs `benches/python/<script> <arg>` and returns its standard output.
fn python(script: &str, arg: &str) -> String {
    let path = format!("{}/benches/python/{script}", env!("CARGO_MANIFEST_DIR"));
    let out = Command::new("python3")
        .args([path.as_str(), arg])
        .output()
        .expect("python3 runs (CPython is on every machine of this kind)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The numbers of a line `a = 1.0, b = 2.0, …`.
fn numbers(line: &str) -> Vec<f64> {
    line.split(',')
        .map(|part| {
            part.rsplit('=')
                .next()
                .unwrap()
                .trim()
                .parse()
                .expect("number")
        })
        .collect()
}

#[test]
fn python_reference_reaches_the_same_state() {
    let out = python("ptsmc_single.py", "2");
    let py = numbers(out.lines().next().expect("state line"));
    // the RBF-PTSMC variant of §4.2, cut to 2 s: what the Python script implements
    let text =
        std::fs::read_to_string(crate::common::scenario_path("paper-4.2.toml")).expect("exists");
    let s = Scenario::from_toml_with(
        &text,
        &[("simulation.duration".into(), toml::Value::Float(2.0))],
    )
    .expect("valid");
    assert_eq!(s.variants[1].name, "rbf-ptsmc");
    let f = &s.variants[1].file;
    let mut w = World::new(f.world_setup());
    let mut last = Last([0.0; 3]);
    run(&mut w, f.steps(), &mut [&mut last]).expect("runs");
    for (k, (p, r)) in py.iter().zip(last.0).enumerate() {
        assert!((p - r).abs() < 1e-9, "axis {k}: python {p} vs skyform {r}");
    }
}

/// The leader's planned position at the last sample, the largest ‖Γ‖ and the closest
/// planned approach to obstacle 0, over the samples at the start of each step.
struct Plan {
    p: [f64; 3],
    max_g: f64,
    min_surface: f64,
}

impl Observer for Plan {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let d = &step.samples[0].desired;
        self.p = [d.p.x, d.p.y, d.p.z];
        self.max_g = self.max_g.max(d.a.norm());
        let c = skyform::math::Vec3::new(0.0, 80.0, 80.0);
        self.min_surface = self.min_surface.min((d.p - c).norm() - 50.0);
        Ok(())
    }
}

#[test]
fn python_planner_reaches_the_same_plan_with_the_detour_rule() {
    // 80 s: the leader is half-way over its sphere
    let out = python("detour_plan.py", "80");
    let mut lines = out.lines();
    let py_p = numbers(lines.next().expect("position line"));
    let py_stats = numbers(lines.next().expect("stats line"));
    // the leader alone (the followers are 60 m away, out of every field it meets)
    let text = std::fs::read_to_string(crate::common::scenario_path("paper-4.3-detour.toml"))
        .expect("exists");
    let s = Scenario::from_toml_with(
        &text,
        &[
            ("simulation.duration".into(), toml::Value::Float(80.0)),
            ("formation.offsets".into(), toml::Value::Array(vec![])),
        ],
    )
    .expect("valid");
    let f = &s.variants[0].file;
    let mut w = World::new(f.world_setup());
    let mut plan = Plan {
        p: [0.0; 3],
        max_g: 0.0,
        min_surface: f64::INFINITY,
    };
    run(&mut w, f.steps(), &mut [&mut plan]).expect("runs");
    // the last sample is at t = 80 s, after the last step; Python prints the state then
    for (k, (p, r)) in py_p.iter().zip(plan.p).enumerate() {
        assert!((p - r).abs() < 1e-6, "axis {k}: python {p} vs skyform {r}");
    }
    assert!(
        (py_stats[0] - plan.max_g).abs() < 1e-9,
        "{py_stats:?} vs {}",
        plan.max_g
    );
    assert!((py_stats[1] - plan.min_surface).abs() < 1e-9);
    assert!(plan.p[2] > 120.0, "half-way over the top: {:?}", plan.p);
}
