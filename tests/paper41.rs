//! Paper §4.1: PTSMC on the helix. Measured numbers are in docs/results.md.

use crate::common::{scenario, simulate};
use skyform::sim::Outcome;

#[test]
fn robust_41_position_settles_within_the_predefined_bound() {
    let s = scenario("paper-4.1-ptsmc.toml");
    let (outcome, sum) = simulate(&s.variants[0].file);
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    let a = &sum.agents[0];
    let bound = sum.bounds.position;
    assert_eq!(bound, 5.5);
    for (axis, p) in ["x", "y", "z"].iter().zip(&a.position) {
        let t = p.settling_time.expect("settles");
        assert!(t < bound, "{axis} settles at {t} s, bound {bound} s");
        // The paper claims 2 s; we measure 1.51 s (docs/results.md).
        assert!(t < 2.0, "{axis} settles at {t} s, paper claims < 2 s");
    }
}

/// The §4.1 robust run with one field changed.
fn with(path: &str, value: toml::Value) -> skyform::metrics::RunSummary {
    let text = std::fs::read_to_string(crate::common::scenario_path("paper-4.1-ptsmc.toml"))
        .expect("exists");
    let s =
        skyform::scenario::Scenario::from_toml_with(&text, &[(path.into(), value)]).expect("valid");
    simulate(&s.variants[0].file).1
}

#[test]
fn robust_41_attitude_verdict_hangs_on_epsilon_n_and_the_tolerance() {
    // The mechanism, not a snapshot of a failed claim: the attitude loop tracks the
    // filtered reference x_f to about 0.011 rad, just above the 0.01 rad tolerance, so the
    // settling time jumps with anything that moves that peak across 0.01 (docs/results.md).
    let s = scenario("paper-4.1-ptsmc.toml");
    let (_, sum) = simulate(&s.variants[0].file);
    let t = sum.attitude_settling().expect("settles");
    // settling times are read at the 1 ms step: ±2 ms
    assert!((t - 2.826).abs() <= 2e-3, "attitude settles at {t} s");
    let late = sum.agents[0]
        .attitude
        .iter()
        .map(|a| a.max_abs_after_bound)
        .fold(0.0, f64::max);
    assert!(
        late > 0.01 && late < 0.0125,
        "attitude error after the bound peaks at {late} rad: just above the tolerance"
    );
    // with ε_N = 0 the same loop meets the 1 s claim (0.559 s)
    let t0 = with("controller.position.epsilon_n", toml::Value::Float(0.0))
        .attitude_settling()
        .expect("settles");
    assert!((t0 - 0.559).abs() <= 2e-3, "ε_N = 0: {t0} s");
    // the filter start x_f(0) = A_d(0) (docs/model.md §5.3) moves it the other way (3.392 s)
    let tc = with(
        "controller.filter.start",
        toml::Value::String("command".into()),
    )
    .attitude_settling()
    .expect("settles");
    assert!((tc - 3.392).abs() <= 2e-3, "filter start at A_d(0): {tc} s");
}

#[test]
fn faithful_41_diverges_with_finite_numbers_before() {
    let s = scenario("paper-4.1-ptsmc-faithful.toml");
    let (outcome, sum) = simulate(&s.variants[0].file);
    let Outcome::Diverged(d) = outcome else {
        panic!("faithful §4.1 must diverge, got {outcome:?}")
    };
    // at 0.073 s (docs/results.md), by tilt past 90° (±2 ms: the divergence time is a step index)
    assert!((d.t - 0.073).abs() <= 2e-3, "{d:?}");
    assert!(d.quantity.starts_with("tilt") && d.value > 90.0, "{d:?}");
    assert_eq!(sum.status, "diverged");
    let a = &sum.agents[0];
    // u_z < 0 on 57 steps before it (the independent cross-check counts the same)
    assert_eq!(
        a.infeasible_steps, 57,
        "u_z turned negative before the divergence"
    );
    assert!(a.peak_thrust.is_finite() && a.position.iter().all(|p| p.max_abs.is_finite()));
}

/// Flown positions every 10 ms.
struct Path(Vec<skyform::math::Vec3>);

impl skyform::sim::Observer for Path {
    fn observe(&mut self, step: &skyform::sim::StepView<'_>) -> Result<(), skyform::sim::SimError> {
        if step.step.is_multiple_of(10) {
            self.0.push(step.samples[0].kin.position);
        }
        Ok(())
    }
}

fn flown(name: &str, integrator: &str) -> (Vec<skyform::math::Vec3>, skyform::metrics::RunSummary) {
    let text = std::fs::read_to_string(crate::common::scenario_path(name)).unwrap();
    let ov = [(
        "simulation.integrator".to_string(),
        toml::Value::String(integrator.into()),
    )];
    let s = skyform::scenario::Scenario::from_toml_with(&text, &ov).expect("valid");
    let f = &s.variants[0].file;
    let mut w = skyform::sim::World::new(f.world_setup());
    let mut m = skyform::metrics::MetricsObserver::new(f.metrics, f.bounds(), None);
    let mut p = Path(Vec::new());
    skyform::sim::run(&mut w, f.steps(), &mut [&mut p, &mut m]).expect("runs");
    (p.0, m.into_summary().unwrap())
}

#[test]
fn rk4_at_1_ms_agrees_with_adaptive_dormand_prince() {
    // PTSMC: the two integrators agree to a few nanometres over 20 s (measured 3.2e-9 m)
    let (a, sa) = flown("paper-4.1-ptsmc.toml", "rk4");
    let (b, sb) = flown("paper-4.1-ptsmc.toml", "dopri5");
    assert_eq!(a.len(), b.len());
    let d = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    assert!(d < 1e-7, "max |P_rk4 - P_dopri5| = {d} m");
    assert_eq!(sa.position_settling(), sb.position_settling());
    // FTSMC's |e|^(a-1) terms make its loop stiff near e = 0: the paths differ by
    // ≈0.6 mm, the settling time by no more than a step or two (measured 1.625 / 1.624 s)
    let (a, sa) = flown("paper-4.1-ftsmc.toml", "rk4");
    let (b, sb) = flown("paper-4.1-ftsmc.toml", "dopri5");
    let d = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).norm())
        .fold(0.0, f64::max);
    assert!(d < 2e-3, "FTSMC: max |P_rk4 - P_dopri5| = {d} m");
    let (ta, tb) = (
        sa.position_settling().unwrap(),
        sb.position_settling().unwrap(),
    );
    assert!((ta - tb).abs() < 0.01, "{ta} vs {tb}");
}
