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
    // Measured 1.606 with Γ = 1 (docs/results.md; the paper claims about 200). ±0.1 %: the RBF
    // leakage ×2 moves it to 1.50, ε_N = 0 to 1.86.
    assert!(
        (ratio - 1.6059).abs() < 1.6e-3,
        "ratio {ratio}: plain {ez_plain} m, rbf {ez_rbf} m"
    );
    assert!((ez_rbf - 0.009544).abs() < 1e-5, "{ez_rbf}");
    // settling at the 1 ms step, ±2 ms (the leakage ×2 moves it to 14.6 s)
    let t_rbf = rbf.agents[0].position[2]
        .settling_time
        .expect("RBF z settles to 0.01 m");
    assert!((t_rbf - 1.574).abs() <= 2e-3, "RBF z settles at {t_rbf} s");
    // without the network the limit cycle keeps e_z above 0.01 m to the end (0.0153 m)
    assert_eq!(plain.agents[0].position[2].settling_time, None);
    assert!(ez_plain > 0.01, "{ez_plain}");
    // The estimate cancels part of f_z: its RMS error is below that of no estimate.
    assert!(rbf.agents[0].fz_estimate_rms_error < 0.7 * plain.agents[0].fz_estimate_rms_error);
}

#[test]
fn rbf_weights_stay_bounded_over_200_s() {
    let s = load(&[("simulation.duration".into(), toml::Value::Float(200.0))]);
    let (outcome, sum) = simulate(&s.variants[1].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let w = sum.agents[0].max_abs_weight;
    // Measured 1.391 over 200 s, the same as over 20 s (docs/results.md): the leakage of eq 35
    // holds the weights; ±0.1 %
    assert!((w - 1.3911).abs() < 1.4e-3, "max |W| = {w}");
}
