//! The planner and the formation metrics against closed forms derived by hand (each in
//! its test's comment), never against the program's own earlier output.

use crate::common::simulate;
use skyform::math::Vec3;
use skyform::metrics::{Bounds, FormationMetrics, MetricsConfig, MetricsObserver, RunSummary};
use skyform::plant::Kinematics;
use skyform::reference::RefPoint;
use skyform::scenario::{Scenario, ScenarioFile};
use skyform::sim::{run, Observer, Outcome, Sample, SimError, StepView, World};

fn file(toml: &str) -> ScenarioFile {
    Scenario::from_toml(toml).expect("valid scenario").variants[0]
        .file
        .clone()
}

/// Keeps agent 0's time, plan and reference at every step.
#[derive(Default)]
struct Recorder {
    rows: Vec<(f64, RefPoint, RefPoint)>,
}

impl Observer for Recorder {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let s = &step.samples[0];
        self.rows.push((step.t, s.desired, s.reference));
        Ok(())
    }
}

fn record(f: &ScenarioFile) -> Vec<(f64, RefPoint, RefPoint)> {
    let mut world = World::new(f.world_setup());
    let mut rec = Recorder::default();
    let outcome = run(&mut world, f.steps(), &mut [&mut rec]).expect("runs");
    assert!(matches!(outcome, Outcome::Completed { .. }), "{outcome:?}");
    rec.rows
}

/// A line reference ξ_r = v t, one agent, no obstacles, planner c₁ = 1, c₂ = 2
/// (docs/model.md §3.1). Outside every field Γ = c₁(ξ_r − ξ_d) + c₂(ξ̇_r − ξ̇_d) and
/// ξ̈_r = 0, so e = ξ_d − ξ_r obeys ë = −c₁e − c₂ė, i.e. ë + 2ė + e = 0 (a double root
/// at −1): e = (A + Bt)e^{−t}. The plan starts at rest at ξ_r(0): e(0) = 0 gives A = 0,
/// ė(0) = 0 − v gives B = −v. Hence
///
///   e(t) = −v t e^{−t},  ė(t) = −v (1 − t) e^{−t},  ξ̈_d = ë(t) = v (2 − t) e^{−t}.
///
/// The plan is integrated by RK4 at dt = 1 ms on a time scale of 1 s: a global error of
/// order dt⁴ ≈ 1e-12 relative (measured: 2.5e-14 m). The bound 1e-11 m (and m/s,
/// m/s²) is far below any wrong constant (c₂ = 2.2 changes e(1) by 0.023 m per m/s of v).
#[test]
fn line_reference_plan_lags_by_minus_v_t_exp_minus_t() {
    let v = Vec3::new(1.0, 0.5, -0.25);
    let f = file(
        "[simulation]\nduration = 10.0\n[reference]\nkind = \"line\"\n\
         velocity = [1.0, 0.5, -0.25]\n[planner]\nc1 = 1.0\nc2 = 2.0\n",
    );
    assert_eq!(f.simulation.dt, 1e-3);
    let rows = record(&f);
    let mut worst = [0.0f64; 3];
    for (t, d, r) in &rows {
        let (t, x) = (*t, (-*t).exp());
        let (e, e_dot, e_ddot) = (d.p - r.p, d.v - r.v, d.a - r.a);
        let hand = [-v * t * x, -v * (1.0 - t) * x, v * (2.0 - t) * x];
        for (w, (sim, hand)) in worst.iter_mut().zip([e, e_dot, e_ddot].iter().zip(hand)) {
            *w = w.max((sim - hand).amax());
        }
    }
    eprintln!(
        "line plan vs −v t e^(−t) over {} steps: max |Δe| = {:.1e} m, |Δė| = {:.1e} m/s, |Δë| = {:.1e} m/s²",
        rows.len(),
        worst[0],
        worst[1],
        worst[2]
    );
    assert!(worst.iter().all(|w| *w < 1e-11), "{worst:?}");
    // at a few times, the numbers themselves (e(1) = −v/e: the largest lag)
    for (t, want) in [
        (0.5, 0.5 * (-0.5f64).exp()),
        (1.0, (-1.0f64).exp()),
        (5.0, 5.0 * (-5.0f64).exp()),
    ] {
        let (tk, d, r) = rows[(t / 1e-3f64).round() as usize];
        assert!((tk - t).abs() < 1e-9);
        let e = d.p - r.p;
        assert!(
            (e + v * want).amax() < 1e-9,
            "t = {t}: {e:?} vs {:?}",
            -v * want
        );
    }
}

/// A hover reference inside a sphere's range, no virtual force (docs/model.md §3.1,
/// §3.3, §3.5). At rest the plan obeys 0 = Γ = c₁(ξ_r − ξ_d) + |φ′(X)| n̂ with n̂ the
/// outward normal of the sphere (centre O, radius R_k) at ξ_d and X = ‖ξ_d − O‖ − R_k.
/// Both terms lie on the line through O and ξ_r, so the plan rests on the ray from O
/// through ξ_r at a distance d from O with
///
///   c₁ (d − d_r) = k_ς (1/X − 1/R_ς) / X²,  X = d − R_k,  d_r = ‖ξ_r − O‖,
///
/// the plan pushed outwards of ξ_r (d > d_r; the brief's c₁(d_r − d) has the sign the
/// other way round). The left side rises and the right side falls in d on
/// (R_k, R_k + R_ς), so the root is unique; X_min = 0.1 m does not enter when the root
/// has X > 0.1 (asserted). Linearised about the root the plan is a damped oscillator
/// (damping c₂ = 2 s⁻¹: its transient decays like e^{−t}), so after 40 s the residual is
/// ≈ e^{−40} m: the final plan matches the root to round-off.
#[test]
fn hover_plan_rests_where_attraction_balances_the_sphere() {
    let (c1, k, range, x_min) = (1.0, 50.0, 5.0, 0.1); // docs/scenarios.md defaults
    let center = Vec3::new(3.0, 4.0, 0.0);
    let radius = 2.0;
    let n = Vec3::new(2.0, -1.0, 2.0) / 3.0;
    let d_r = 4.0;
    let xi_r = center + n * d_r;
    let f = file(&format!(
        "[simulation]\nduration = 40.0\n[reference]\nkind = \"hover\"\nposition = [{}, {}, {}]\n\
         [initial]\nposition = [{}, {}, {}]\n[planner]\nc1 = {c1:?}\nk_rep = {k:?}\nrange = {range:?}\n\
         [planner.virtual_force]\nenabled = false\n\
         [[obstacles]]\ncenter = [3.0, 4.0, 0.0]\nradius = {radius:?}\n",
        xi_r.x, xi_r.y, xi_r.z, xi_r.x, xi_r.y, xi_r.z
    ));
    // bisection on d ∈ (R_k + X_min, R_k + R_ς): g(d) < 0 at the left end, > 0 at the right
    let g = |d: f64| {
        let x: f64 = d - radius;
        c1 * (d - d_r) - k * (1.0 / x - 1.0 / range) / (x * x)
    };
    let (mut lo, mut hi) = (radius + x_min, radius + range);
    assert!(g(lo) < 0.0 && g(hi) > 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) < 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let d = 0.5 * (lo + hi);
    let (offset, clearance) = (d - d_r, d - radius);
    assert!(clearance > x_min && clearance < range);
    // the plan itself at the end
    let rows = record(&f);
    let (t, plan, _) = rows.last().copied().expect("samples");
    let want = center + n * d;
    let dp = (plan.p - want).amax();
    eprintln!(
        "hover plan at t = {t}: root d = {d:.12} m (offset {offset:.12} m, clearance {clearance:.12} m), \
         plan off by {dp:.1e} m, |ξ̇_d| = {:.1e}",
        plan.v.amax()
    );
    assert!(dp < 1e-9, "{:?} vs {want:?}", plan.p);
    // and the summary metrics
    let (outcome, summary) = simulate(&f);
    assert!(matches!(outcome, Outcome::Completed { .. }));
    let fm = formation(&summary, 0);
    let planned_clearance_end = (plan.p - center).norm() - radius;
    eprintln!(
        "final_plan_offset = {:.12} (hand {offset:.12}), clearance at the end {planned_clearance_end:.12} \
         (hand {clearance:.12}), min_planned_surface_distance = {:.12} (hand: the start, {})",
        fm.final_plan_offset,
        fm.min_planned_surface_distance[0],
        d_r - radius
    );
    assert!((fm.final_plan_offset - offset).abs() < 1e-9);
    assert!((planned_clearance_end - clearance).abs() < 1e-9);
    // the plan starts at ξ_r and only moves outwards (an oscillation about the root whose
    // first minimum is the start): the closest planned approach is X(0) = d_r − R_k
    assert!((fm.min_planned_surface_distance[0] - (d_r - radius)).abs() < 1e-12);
    assert!(fm.max_plan_offset >= offset - 1e-9);
}

fn formation(s: &RunSummary, agent: usize) -> FormationMetrics {
    s.agents[agent].formation.clone().expect("planner metrics")
}

/// A synthetic sample: agent `agent` flown at `position`, planning `desired`, with
/// reference `reference`; everything else zero.
fn sample(agent: usize, position: Vec3, reference: RefPoint, desired: RefPoint) -> Sample {
    Sample {
        agent,
        kin: Kinematics::at_rest(position),
        reference,
        desired,
        e: position - desired.p,
        u: Vec3::new(0.0, 0.0, 9.81),
        thrust: 1.1 * 9.81,
        ..Sample::blank()
    }
}

fn point(p: Vec3, v: Vec3) -> RefPoint {
    RefPoint {
        p,
        v,
        a: Vec3::zeros(),
    }
}

const DT: f64 = 1e-3;

/// Feeds the samples of `steps` steps (`at(k)`: the agents' samples at t = k·dt) to the
/// library's metrics observer (planner on, no obstacles) and returns its summary.
fn metrics(cfg: MetricsConfig, steps: usize, at: impl Fn(usize) -> Vec<Sample>) -> RunSummary {
    let mut m = MetricsObserver::new(
        cfg,
        Bounds {
            position: 5.5,
            attitude: 1.5,
        },
        Some(Vec::new()),
    );
    for k in 0..=steps {
        let samples = at(k);
        let view = StepView {
            step: k as u64,
            t: k as f64 * DT,
            dt: DT,
            samples: &samples,
            link: None,
            contacts: &[],
            crashed: &[],
            sensed: &[],
        };
        m.observe(&view).expect("observes");
    }
    m.finish(&Outcome::Completed {
        t_end: steps as f64 * DT,
    })
    .expect("finishes");
    m.into_summary().expect("summary")
}

/// A reference ξ_r = (0, t, 0) at 1 m/s; the plan 2 m behind it moves with it except
/// between steps k₀ and k₁, where it moves at `crawl` m/s (0: frozen) and falls further
/// behind. docs/outputs.md, docs/scenarios.md `[metrics]`: a sample is stalled while
/// ξ̇_d·ξ̇_r/‖ξ̇_r‖ < stall_fraction·‖ξ̇_r‖ (0.1 m/s here) and the along-track lag exceeds
/// stall_lag (1 m). Lag ≥ 2 m throughout, so exactly the samples k₀ ≤ k < k₁ are stalled
/// when crawl < 0.1 and none when crawl > 0.1: longest_stall = (k₁ − k₀)·dt, and `stuck`
/// exactly when that exceeds stuck_time (10 s). From k₁ on the plan is back 2 m behind.
///
/// The capture clock (offset > capture_distance = 10 m, not stalled, no obstacle) is
/// disjoint from the stall: while stalled it does not run, whatever the offset. The
/// crawl at 0.11 m/s is no stall, and its offset 2 + 0.89(k − k₀)dt exceeds 10 m from
/// k − k₀ = 8989 to k₁ − 1: capture_duration = (k₁ − k₀ − 8989)·dt.
fn stall_run(cfg: MetricsConfig, lag0: f64, k0: usize, k1: usize, crawl: f64) -> FormationMetrics {
    let steps = k1 + 2000;
    let s = metrics(cfg, steps, |k| {
        let t = k as f64 * DT;
        let y = Vec3::y();
        let (behind, speed) = if k < k0 {
            (lag0, 1.0)
        } else if k < k1 {
            (lag0 + (1.0 - crawl) * (k - k0) as f64 * DT, crawl)
        } else {
            (lag0, 1.0) // back on its slot: nothing after k₁ is stalled or away
        };
        let r = point(y * t, y);
        let d = point(y * (t - behind), y * speed);
        vec![sample(0, d.p, r, d)]
    });
    formation(&s, 0)
}

#[test]
fn frozen_plan_stalls_for_the_hand_time_and_is_stuck_past_the_threshold() {
    let cfg = MetricsConfig::default();
    assert_eq!(
        (cfg.stuck_time, cfg.stall_fraction, cfg.stall_lag),
        (10.0, 0.1, 1.0)
    );
    let k0 = 2000;
    for (len, crawl, stalled, stuck) in [
        (9_900, 0.0, true, false),
        (10_100, 0.0, true, true),
        (10_100, 0.09, true, true),   // below the fraction: still a stall
        (10_100, 0.11, false, false), // above it: progress
        (3_000, 0.0, true, false),
    ] {
        let f = stall_run(cfg, 2.0, k0, k0 + len, crawl);
        let hand = if stalled { len as f64 * DT } else { 0.0 };
        eprintln!(
            "frozen {len} steps at {crawl} m/s: longest_stall = {:.9} s (hand {hand:.3}), stuck = {}, capture {}",
            f.longest_stall, f.stuck, f.capture_duration
        );
        assert!(
            (f.longest_stall - hand).abs() < 1e-9,
            "{} vs {hand}",
            f.longest_stall
        );
        assert_eq!(f.stuck, stuck);
        // a stalled plan is not away: the capture clock does not run (offset ≤ 12.1 m)
        let capture = if stalled || (1.0 - crawl) * len as f64 * DT <= 8.0 {
            0.0
        } else {
            (len - 8989) as f64 * DT
        };
        assert!(
            (f.capture_duration - capture).abs() < 1e-9,
            "capture {} vs {capture}",
            f.capture_duration
        );
    }
    // the plan on its reference when it freezes: the lag t − t₀ exceeds stall_lag = 1 m
    // only after 1 s, so the stall is the frozen time minus 1 s (± one step at the edge)
    let f = stall_run(cfg, 0.0, k0, k0 + 12_000, 0.0);
    eprintln!(
        "frozen 12 s from the reference: longest_stall = {:.9} s (hand 11 ± dt)",
        f.longest_stall
    );
    assert!((f.longest_stall - 11.0).abs() <= DT + 1e-9);
    assert!(f.stuck);
    let f = stall_run(cfg, 0.0, k0, k0 + 10_900, 0.0);
    assert!(
        (f.longest_stall - 9.9).abs() <= DT + 1e-9 && !f.stuck,
        "{}",
        f.longest_stall
    );
}

/// The plan moves with its 1 m/s reference but `side` m to its side between steps k₀ and
/// k₁ (lag 0: never stalled; no obstacles). docs/outputs.md: capture_duration is the
/// longest stretch with ‖ξ_d − ξ_r‖ > capture_distance (10 m) while not stalled and not
/// near an obstacle, so it is (k₁ − k₀)·dt for side > 10 and 0 for side < 10, and
/// `captured` exactly when it exceeds capture_time (20 s).
#[test]
fn a_plan_held_aside_is_captured_past_the_threshold() {
    let cfg = MetricsConfig::default();
    assert_eq!((cfg.capture_distance, cfg.capture_time), (10.0, 20.0));
    let k0 = 1000;
    for (len, side, hand, captured) in [
        (19_500, 12.0, 19.5, false),
        (20_500, 12.0, 20.5, true),
        (20_500, 9.9, 0.0, false),
    ] {
        let s = metrics(cfg, k0 + len + 1000, |k| {
            let t = k as f64 * DT;
            let r = point(Vec3::y() * t, Vec3::y());
            let aside = if (k0..k0 + len).contains(&k) {
                side
            } else {
                0.0
            };
            let d = point(r.p + Vec3::x() * aside, r.v);
            vec![sample(0, d.p, r, d)]
        });
        let f = formation(&s, 0);
        eprintln!(
            "aside {side} m for {len} steps: capture_duration = {:.9} s (hand {hand}), captured = {}",
            f.capture_duration, f.captured
        );
        assert!((f.capture_duration - hand).abs() < 1e-9);
        assert_eq!(f.captured, captured);
        assert_eq!(f.longest_stall, 0.0);
        assert!((f.max_plan_offset - side).abs() < 1e-12);
    }
}

/// Two hovering agents whose flown distance is d(t) = d_min + |t − 5 s|·(1 m/s) over
/// 10 s. min_agent_distance = d_min (reached at the sample t = 5 s); the default safety
/// distance is 2(arm + propeller radius) = 2(0.21 + 0.127) = 0.674 m (docs/outputs.md),
/// so separation_violation exactly when d_min < 0.674; the one encounter's closest point
/// is d_min at 5 s.
#[test]
fn separation_minimum_and_violation_are_the_hand_ones() {
    for (d_min, violation) in [(0.6, true), (0.7, false), (0.673, true), (0.675, false)] {
        let s = metrics(MetricsConfig::default(), 10_000, |k| {
            let d = d_min + (k as f64 - 5000.0).abs() * DT;
            let r0 = point(Vec3::zeros(), Vec3::zeros());
            let r1 = point(Vec3::x() * d, Vec3::zeros());
            vec![sample(0, r0.p, r0, r0), sample(1, r1.p, r1, r1)]
        });
        assert!((s.safety_distance.expect("planner") - 0.674).abs() < 1e-12);
        for a in 0..2 {
            let f = formation(&s, a);
            assert!((f.min_agent_distance.expect("came close") - d_min).abs() < 1e-12);
            assert_eq!(f.separation_violation, violation, "d_min = {d_min}");
        }
        assert_eq!(s.encounters.len(), 1, "{:?}", s.encounters);
        let e = &s.encounters[0];
        eprintln!(
            "d_min {d_min}: closest {} at {} s, violation {}",
            e.closest, e.t_closest, e.violation
        );
        assert!((e.closest - d_min).abs() < 1e-12 && (e.t_closest - 5.0).abs() < 1e-9);
        assert_eq!(e.violation, violation);
    }
}
