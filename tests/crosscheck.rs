//! An independent pure-Python implementation of the single-agent loop
//! (`benches/python/ptsmc_single.py`) must land on the same state as skyform.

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

#[test]
fn python_reference_reaches_the_same_state() {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/benches/python/ptsmc_single.py"
    );
    let out = Command::new("python3")
        .args([script, "2"])
        .output()
        .expect("python3 runs (CPython is on every machine of this kind)");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().next().expect("state line");
    let py: Vec<f64> = line
        .split(',')
        .map(|part| {
            part.rsplit('=')
                .next()
                .unwrap()
                .trim()
                .parse()
                .expect("number")
        })
        .collect();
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
