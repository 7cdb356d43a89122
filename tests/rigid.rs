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
    assert!((ez - 0.01052).abs() <= 5e-5, "{ez}");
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
    // pinned to docs/results.md's numbers, ±1 % (they are printed to two or three digits)
    assert!((peak - 589.0).abs() <= 5.9, "{peak}");
    let demand = sum.agents[0].peak_rotor_demand;
    assert!((demand - 55.0).abs() <= 0.55, "{demand} N");
    let (real, _) = hover("min_thrust = 0.0\nmax_thrust = 8.0");
    let Outcome::Diverged(d) = real else {
        panic!("{real:?}")
    };
    // lost at 0.73 s (docs/results.md)
    assert!((d.t - 0.73).abs() <= 0.005, "{d:?}");
}

/// Flown positions of agent 0 at every step.
struct Flown(Vec<skyform::math::Vec3>);

impl skyform::sim::Observer for Flown {
    fn observe(&mut self, s: &skyform::sim::StepView<'_>) -> Result<(), skyform::sim::SimError> {
        self.0.push(s.samples[0].kin.position);
        Ok(())
    }
}

fn flown(file: &skyform::scenario::ScenarioFile) -> Vec<skyform::math::Vec3> {
    let mut w = skyform::sim::World::new(file.world_setup());
    let mut p = Flown(Vec::new());
    skyform::sim::run(&mut w, file.steps(), &mut [&mut p]).expect("runs");
    p.0
}

/// The rigid-body table of docs/results.md and the numbers of the paragraph below it, pinned.
/// Tolerances: settling times ±2 ms (read at the 1 ms step), divergence times ±2 ms,
/// steady errors ±0.05 mm (the table prints 0.1 mm), rotor demands ±0.1 %.
#[test]
fn rigid_body_numbers_match_the_results_table() {
    use skyform::control::{AttitudeLaw, FtsmcAttitude, FtsmcPosition, PositionLaw};
    let s = scenario("rigid-4.1.toml");
    let file = |name: &str| {
        s.variants
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("variant {name}"))
            .file
            .clone()
    };
    let settles = |sum: &RunSummary, want: f64, what: &str| {
        let t = sum.position_settling().unwrap_or(f64::NAN);
        assert!(
            (t - want).abs() <= 2e-3,
            "{what}: settles {t} s, docs/results.md {want}"
        );
    };
    let steady = |sum: &RunSummary, want_mm: f64, what: &str| {
        let e = sum.agents[0].steady_max_abs_ez.expect("steady window") * 1e3;
        assert!(
            (e - want_mm).abs() <= 0.05,
            "{what}: steady {e} mm, docs/results.md {want_mm}"
        );
    };
    let diverges = |f: &skyform::scenario::ScenarioFile, want: f64, what: &str| {
        let (o, _) = simulate(f);
        let Outcome::Diverged(d) = o else {
            panic!("{what} completed")
        };
        assert!(
            (d.t - want).abs() <= 2e-3,
            "{what}: diverges {} s, docs/results.md {want}",
            d.t
        );
    };

    let paper = file("paper-model");
    let ideal = file("rigid-ideal");
    let (_, sp) = simulate(&paper);
    let (_, si) = simulate(&ideal);
    settles(&sp, 1.512, "paper-model");
    steady(&sp, 6.4, "paper-model");
    settles(&si, 1.511, "rigid-ideal");
    steady(&si, 6.3, "rigid-ideal");
    // the rigid body with ideal rotors stays within 2.7 mm of the paper model over 20 s
    let gap = flown(&paper)
        .iter()
        .zip(flown(&ideal))
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max);
    assert!((gap - 2.697e-3).abs() <= 0.01e-3, "gap {gap} m");
    // peak rotor demand with the paper's J: 31 330 N on one rotor
    let demand = si.agents[0].peak_rotor_demand;
    assert!((demand - 31_330.0).abs() <= 31.0, "{demand} N");

    for (tc, settle, mm) in [(0.005, Some(1.461), 8.8), (0.01, None, 10.5)] {
        let mut f = ideal.clone();
        f.vehicle.rotors.time_constant = tc;
        let (o, sum) = simulate(&f);
        assert!(matches!(o, Outcome::Completed { .. }), "{tc}: {o:?}");
        match settle {
            Some(t) => settles(&sum, t, "rigid-ideal with lag"),
            // z never gets back under 0.01 m for good
            None => assert_eq!(sum.agents[0].position[2].settling_time, None),
        }
        steady(&sum, mm, "rigid-ideal with lag");
    }
    diverges(&file("rigid-lag"), 0.094, "rigid-lag");
    diverges(&file("rigid-limits"), 2.145, "rigid-limits");
    diverges(&file("rigid-realistic"), 0.229, "rigid-realistic");

    // the FTSMC baseline survives the 20 ms lag (settles 1.627 s) but not the rotor limits
    let ftsmc = |mut f: skyform::scenario::ScenarioFile| {
        f.controller.position = PositionLaw::Ftsmc(FtsmcPosition::default());
        f.controller.attitude = AttitudeLaw::Ftsmc(FtsmcAttitude::default());
        f
    };
    let (o, sum) = simulate(&ftsmc(file("rigid-lag")));
    assert!(
        matches!(o, Outcome::Completed { .. }),
        "FTSMC with lag: {o:?}"
    );
    settles(&sum, 1.627, "FTSMC with 20 ms lag");
    let (o, _) = simulate(&ftsmc(file("rigid-limits")));
    assert!(
        matches!(o, Outcome::Diverged(_)),
        "FTSMC with limits: {o:?}"
    );
}
