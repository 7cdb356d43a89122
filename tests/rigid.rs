//! Beyond the paper: the §4.1 PTSMC flown by the rigid-body plant
//! (`scenarios/rigid-4.1.toml`) — what the paper's model leaves out, one thing at a time.

use crate::common::{scenario, simulate};
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;
use skyform::sim::Outcome;
use std::collections::BTreeMap;

fn runs() -> BTreeMap<String, (Outcome, RunSummary)> {
    scenario("rigid-4.1.toml")
        .variants
        .iter()
        .map(|v| (v.name.clone(), simulate(&v.file)))
        .collect()
}

fn settle(s: &RunSummary) -> f64 {
    s.position_settling().unwrap_or(f64::NAN)
}

#[test]
fn rigid_body_with_ideal_rotors_flies_like_the_paper_model_and_lag_or_limits_break_it() {
    let r = runs();
    let (paper, ideal) = (&r["paper-model"], &r["rigid-ideal"]);
    assert!(matches!(paper.0, Outcome::Completed { .. }));
    assert!(matches!(ideal.0, Outcome::Completed { .. }));
    // same controller, same position settling to 0.01 s (measured 1.512 vs 1.511 s)
    assert!(
        (settle(&paper.1) - settle(&ideal.1)).abs() < 0.01,
        "{} vs {}",
        settle(&paper.1),
        settle(&ideal.1)
    );
    let steady = |s: &RunSummary| s.agents[0].steady_max_abs_ez.unwrap();
    assert!((steady(&paper.1) / steady(&ideal.1) - 1.0).abs() < 0.05);
    // with the paper's J = 1.22 kg·m² the torques need absurd rotor thrusts (measured peak
    // demand 31 330 N on one rotor; hover is 2.7 N)
    assert!(ideal.1.agents[0].peak_rotor_demand > 1e4);
    assert_eq!(
        paper.1.agents[0].peak_rotor_demand, 0.0,
        "the paper model has no rotors"
    );
    // 20 ms of motor lag: the attitude loop loses the vehicle (measured t = 0.094 s)
    let Outcome::Diverged(d) = &r["rigid-lag"].0 else {
        panic!("rigid-lag completed")
    };
    assert!(d.t < 0.5 && d.quantity.starts_with("tilt"), "{d:?}");
    // rotor limits of thrust-to-weight 3 cannot give the demanded torques: the rotors sit
    // on their limits nearly every step until the vehicle is lost
    for v in ["rigid-limits", "rigid-realistic"] {
        let (outcome, sum) = &r[v];
        let Outcome::Diverged(d) = outcome else {
            panic!("{v}: {outcome:?}")
        };
        let steps = (d.t / 1e-3).round() as u64;
        let clamped = sum.agents[0].rotor_clamped_steps;
        assert!(
            clamped as f64 > 0.9 * steps as f64,
            "{v}: {clamped} of {steps}"
        );
    }
}

#[test]
fn motor_lag_up_to_10_ms_is_tolerated() {
    let text = std::fs::read_to_string(crate::common::scenario_path("rigid-4.1.toml")).unwrap();
    let ov = [(
        "rigid-ideal:vehicle.rotors.time_constant".to_string(),
        toml::Value::Float(0.01),
    )];
    let s = Scenario::from_toml_with(&text, &ov).expect("valid");
    let v = s.variants.iter().find(|v| v.name == "rigid-ideal").unwrap();
    let (outcome, sum) = simulate(&v.file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    // it flies, less precisely (measured steady max |e_z| 10.5 mm vs 6.4 mm without lag)
    let ez = sum.agents[0].steady_max_abs_ez.unwrap();
    assert!(ez > 0.007 && ez < 0.02, "{ez}");
}

#[test]
fn one_centimetre_at_hover_needs_rotor_thrusts_far_beyond_a_real_rotor() {
    let hover = |limits: &str| {
        let text = format!(
            r#"
[simulation]
duration = 5.0
[reference]
kind = "line"
velocity = [0.0, 0.0, 0.0]
[initial]
position = [0.01, 0.0, 0.0]
[vehicle]
model = "rigid-body"
inertia = [0.0123, 0.0123, 0.0224]
[vehicle.rotors]
{limits}
"#
        );
        let s = Scenario::from_toml(&text).expect("valid");
        simulate(&s.variants[0].file)
    };
    let (free, sum) = hover("min_thrust = -100.0\nmax_thrust = 100.0");
    assert!(matches!(free, Outcome::Completed { .. }), "{free:?}");
    // the attitude loop asks for hundreds of rad/s² (measured 589 rad/s² in roll), which
    // with J = 0.0123 kg·m² and a 0.21 m arm needs up to 55 N on one rotor (hover 2.7 N)
    let peak = sum.agents[0].peak_tau.iter().fold(0.0f64, |m, t| m.max(*t));
    assert!(peak > 300.0, "{peak}");
    let demand = sum.agents[0].peak_rotor_demand;
    assert!(demand > 30.0, "{demand} N");
    let (real, _) = hover("min_thrust = 0.0\nmax_thrust = 8.0");
    assert!(matches!(real, Outcome::Diverged(_)), "{real:?}");
}
