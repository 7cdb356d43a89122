//! Paper §4.2: PTSMC against RBF-PTSMC under f_z = 1.0 + 0.5 sin t.

use crate::common::{scenario_path, simulate};
use skyform::scenario::Scenario;
use skyform::sim::Outcome;

fn load(overrides: &[(String, toml::Value)]) -> Scenario {
    let text = std::fs::read_to_string(scenario_path("paper-4.2.toml")).expect("exists");
    Scenario::from_toml_with(&text, overrides).expect("valid")
}

#[test]
fn rbf_improves_steady_z_accuracy_and_settles_no_slower() {
    let s = load(&[]);
    assert_eq!(s.variants[0].name, "ptsmc");
    assert_eq!(s.variants[1].name, "rbf-ptsmc");
    let (_, plain) = simulate(&s.variants[0].file);
    let (_, rbf) = simulate(&s.variants[1].file);
    let ez_plain = plain.agents[0].steady_max_abs_ez.expect("window reached");
    let ez_rbf = rbf.agents[0].steady_max_abs_ez.expect("window reached");
    let ratio = ez_plain / ez_rbf;
    // Measured 1.61 with Γ = 1 (README); the paper claims about 200.
    assert!(
        ratio > 1.3,
        "ratio {ratio}: plain {ez_plain} m, rbf {ez_rbf} m"
    );
    assert!(ratio < 200.0);
    let t_rbf = rbf.agents[0].position[2]
        .settling_time
        .expect("RBF z settles to 0.01 m");
    if let Some(t_plain) = plain.agents[0].position[2].settling_time {
        assert!(
            t_rbf <= t_plain,
            "RBF z settles at {t_rbf} s, plain at {t_plain} s"
        );
    }
    // The estimate cancels part of f_z: its RMS error is below that of no estimate.
    assert!(rbf.agents[0].fz_estimate_rms_error < 0.7 * plain.agents[0].fz_estimate_rms_error);
}

#[test]
fn rbf_weights_stay_bounded_over_200_s() {
    let s = load(&[("simulation.duration".into(), toml::Value::Float(200.0))]);
    let (outcome, sum) = simulate(&s.variants[1].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let w = sum.agents[0].max_abs_weight;
    // Measured 1.39 over 200 s; leakage bounds the weights well below 5.
    assert!(w.is_finite() && w < 5.0, "max |W| = {w}");
    assert!(w > 0.1, "the network learned something: max |W| = {w}");
}
