//! Paper §4.1: PTSMC on the helix. Measured numbers are in README.md.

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
        // The paper claims 2 s; we measure 1.51 s (README).
        assert!(t < 2.0, "{axis} settles at {t} s, paper claims < 2 s");
    }
}

#[test]
fn robust_41_attitude_settles_but_misses_its_bound() {
    let s = scenario("paper-4.1-ptsmc.toml");
    let (_, sum) = simulate(&s.variants[0].file);
    let t = sum
        .attitude_settling()
        .expect("attitude error settles to 0.01 rad");
    // Measured 2.83 s against the bound T_c3 + T_c4 = 1.5 s: the bound assumes a
    // reference with bounded derivatives, but A_d moves fast while the position loop
    // converges. README reports it; if this starts failing because t < 1.5, update it.
    assert!(
        t > sum.bounds.attitude,
        "attitude now settles in {t} s: update README"
    );
    assert!(t < 3.5, "attitude settles at {t} s");
}

#[test]
fn faithful_41_diverges_with_finite_numbers_before() {
    let s = scenario("paper-4.1-ptsmc-faithful.toml");
    let (outcome, sum) = simulate(&s.variants[0].file);
    let Outcome::Diverged(d) = outcome else {
        panic!("faithful §4.1 must diverge, got {outcome:?}")
    };
    assert!(d.t < 1.0, "diverges within the first second: {d:?}");
    assert_eq!(sum.status, "diverged");
    let a = &sum.agents[0];
    assert!(
        a.infeasible_steps > 0,
        "u_z turned negative before the divergence"
    );
    assert!(a.peak_thrust.is_finite() && a.position.iter().all(|p| p.max_abs.is_finite()));
}
