//! Helpers shared by the end-to-end tests.

use skyform::metrics::{MetricsObserver, RunSummary};
use skyform::scenario::{Scenario, ScenarioFile};
use skyform::sim::{run, Outcome, World};
use std::path::PathBuf;

/// One agent flying along +y straight at a sphere of radius 10 m centred on its path,
/// 120 s, default planner (append `[planner.virtual_force]` keys to change the rule).
pub const HEAD_ON: &str = include_str!("../scenarios/planner-head-on.toml");

/// Path of a shipped scenario.
pub fn scenario_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

/// Parses a shipped scenario.
pub fn scenario(name: &str) -> Scenario {
    let text = std::fs::read_to_string(scenario_path(name)).expect("shipped scenario exists");
    Scenario::from_toml(&text).expect("shipped scenario is valid")
}

/// Runs one validated file and returns the outcome and summary.
pub fn simulate(file: &ScenarioFile) -> (Outcome, RunSummary) {
    let mut world = World::new(file.world_setup());
    let mut m = MetricsObserver::new(
        file.metrics,
        file.bounds(),
        file.planner.map(|_| file.obstacles.clone()),
    )
    .with_collisions(file.collision_model());
    let outcome = run(&mut world, file.steps(), &mut [&mut m]).expect("no observer errors");
    (outcome, m.into_summary().expect("finished"))
}

/// Runs a RotorPy reference script into `dir` (`python3 SCRIPT DIR`). RotorPy is installed
/// by `scripts/test` (tests/python/requirements.txt); a missing RotorPy fails the test, in
/// CI or not: without it the comparison did not happen.
pub fn run_rotorpy(script: &std::path::Path, dir: &std::path::Path) {
    run_rotorpy_with(script, dir, &[]);
}

/// [`run_rotorpy`] with more arguments after the folder.
pub fn run_rotorpy_with(script: &std::path::Path, dir: &std::path::Path, args: &[&str]) {
    let out = std::process::Command::new("python3")
        .arg(script)
        .arg(dir)
        .args(args)
        .output();
    if !matches!(&out, Ok(o) if o.status.success()) {
        let why = match &out {
            Ok(o) => String::from_utf8_lossy(&o.stderr).to_string(),
            Err(e) => e.to_string(),
        };
        panic!(
            "RotorPy could not run (pip install rotorpy==3.0.0, or run scripts/test, which \
             installs tests/python/requirements.txt): {script:?}: {why}"
        );
    }
}
