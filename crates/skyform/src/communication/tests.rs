//! The link in the loop: what a planner cannot hear it does not avoid, the ages it
//! reports, and the same bits on every thread count and kernel.

use crate::metrics::{MetricsObserver, RunSummary};
use crate::scenario::{Scenario, ScenarioFile};
use crate::sim::{run, Observer, Sample, SimError, StepView, World};

/// Two agents flying +y side by side 3 m apart (inside R_ς = 5 m), then `extra`.
fn pair(extra: &str) -> ScenarioFile {
    let text = format!(
        "[simulation]\nduration = 3.0\n[reference]\nkind = \"line\"\nstart = [0.0, 0.0, 10.0]\n\
         velocity = [0.0, 1.0, 0.0]\n[initial]\nfrom_reference = true\n\
         [formation]\noffsets = [[3.0, 0.0, 0.0]]\n[planner]\n{extra}"
    );
    Scenario::from_toml(&text).expect("valid").variants[0]
        .file
        .clone()
}

/// The planned positions of every agent at every step.
#[derive(Default)]
struct Plans(Vec<Vec<[u64; 3]>>);

impl Observer for Plans {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let bits = |s: &Sample| s.desired.p.map(f64::to_bits).into();
        self.0.push(step.samples.iter().map(bits).collect());
        Ok(())
    }
}

fn fly(file: &ScenarioFile) -> (RunSummary, Plans) {
    let mut world = World::new(file.world_setup());
    let mut metrics = MetricsObserver::new(file.metrics, file.bounds(), Some(Vec::new()));
    let mut plans = Plans::default();
    run(&mut world, file.steps(), &mut [&mut metrics, &mut plans]).expect("runs");
    (metrics.into_summary().expect("finished"), plans)
}

/// Agent 0's plan alone (the same file without the follower).
fn alone() -> Plans {
    let mut f = pair("");
    f.formation.offsets.clear();
    fly(&f).1
}

fn agent(p: &Plans, i: usize) -> Vec<[u64; 3]> {
    p.0.iter().map(|s| s[i]).collect()
}

#[test]
fn a_link_that_loses_everything_or_does_not_reach_leaves_each_planner_alone() {
    let single = agent(&alone(), 0);
    let ideal = agent(&fly(&pair("")).1, 0);
    assert_ne!(ideal, single, "the ideal pair repels (the test could fail)");
    for link in [
        "[communication]\nloss = 1.0\n",
        "[communication]\nrange = 2.0\nrate = 50.0\n",
    ] {
        let (summary, plans) = fly(&pair(link));
        assert_eq!(agent(&plans, 0), single, "{link}: agent 0 flies as alone");
        let c = summary.communication.expect("link metrics");
        assert_eq!(c.delivered, 0, "{link}: {c:?}");
        assert_eq!(c.message_age_mean, None);
    }
    // the ideal link and a perfect link at every step fly the same pair (to rounding:
    // the received table sums the neighbours in sender order, the grid in its own)
    let every = fly(&pair("[communication]\nrate = 1000.0\n")).1;
    assert_eq!(agent(&every, 0), ideal);
}

#[test]
fn a_latency_of_one_period_is_the_age_the_metrics_report() {
    // 10 Hz, 100 ms: the message of step 100k arrives at step 100(k + 1) and is held
    // until the next one, so the ages in use run 0.100 … 0.199 s
    let (s, _) = fly(&pair("[communication]\nrate = 10.0\nlatency = 0.1\n"));
    let c = s.communication.expect("link metrics");
    assert_eq!(c.delivered_share, Some(1.0), "{c:?}");
    let max = c.message_age_max.expect("ages");
    assert!((max - 0.199).abs() < 1e-12, "{c:?}");
    let mean = c.message_age_mean.expect("ages");
    assert!((mean - 0.1495).abs() < 1e-4, "{c:?}");
    assert_eq!(c.stale_share, Some(0.0));
    // and per encounter (3 m < pair_range = 5 m: one encounter over the run)
    let m = s.encounters[0].messages.expect("message record");
    assert!(m
        .max_age
        .iter()
        .all(|a| a.is_some_and(|a| (a - 0.199).abs() < 1e-12)));
    // before the first arrival (steps 0–99 of 3 001) nothing was known: stale
    for share in m.stale_share {
        assert!((share - 100.0 / 3001.0).abs() < 1e-9, "{m:?}");
    }
}

#[test]
fn losses_show_in_the_delivered_share_and_the_stale_uses() {
    let (s, _) = fly(&pair("[communication]\nrate = 10.0\nloss = 0.5\n"));
    let c = s.communication.expect("link metrics");
    let share = c.delivered_share.expect("sent");
    // 2 × 31 copies: the share of a fair coin, within 4σ
    assert!((share - 0.5).abs() < 4.0 * (0.25f64 / 62.0).sqrt(), "{c:?}");
    assert!(c.stale_share.is_some_and(|s| s > 0.1), "{c:?}");
}

/// 64 agents (the parallel paths start at 64), every link feature on.
fn swarm(kernel: &str, parallel: bool) -> String {
    let text = format!(
        "seed = 3\n[simulation]\nduration = 1.0\nkernel = \"{kernel}\"\nparallel = {parallel}\n\
         [reference]\nkind = \"line\"\nvelocity = [0.0, 1.0, 0.0]\n[initial]\nfrom_reference = true\n\
         [formation.lattice]\ncount = [4, 4, 4]\nspacing = 3.0\n[planner]\n\
         [communication]\nrate = 50.0\nlatency = 0.03\njitter = 0.01\nrange = 7.0\nhold = \"extrapolate\"\n\
         loss = {{ kind = \"gilbert-elliott\", good_to_bad = 0.2, bad_to_good = 0.3 }}\n"
    );
    let f = Scenario::from_toml(&text).expect("valid").variants[0]
        .file
        .clone();
    let (s, plans) = fly(&f);
    assert!(s
        .communication
        .is_some_and(|c| c.delivered > 0 && c.delivered < c.messages));
    format!("{:?}\n{:?}\n{s:?}", plans.0, s.communication)
}

#[test]
fn lossy_links_give_the_same_bits_on_every_thread_count_and_kernel() {
    // parts: the plans of every agent at every step, the link's numbers, the summary
    let reference = swarm("scalar", false);
    for (kernel, parallel) in [("scalar", true), ("batched", false), ("batched", true)] {
        let got = swarm(kernel, parallel);
        // the kernels agree on the plans and the messages bit for bit; the vehicles'
        // states (and so the summary) to ~1e-11 m (docs/performance.md), not bitwise
        let parts = if kernel == "scalar" { 3 } else { 2 };
        for (k, (x, y)) in reference
            .split('\n')
            .zip(got.split('\n'))
            .take(parts)
            .enumerate()
        {
            assert!(x == y, "{kernel}, parallel = {parallel}: part {k} differs");
        }
    }
    let batched = swarm("batched", false);
    assert!(
        batched == swarm("batched", true),
        "batched: thread counts differ"
    );
}

#[test]
fn bad_links_are_refused_naming_the_field() {
    let bad = |extra: &str, expect: &[&str]| {
        let text = format!(
            "[simulation]\nduration = 2.0\n[formation]\noffsets = [[3.0, 0.0, 0.0]]\n[planner]\n\
             [communication]\n{extra}"
        );
        let e = Scenario::from_toml(&text).expect_err(extra).to_string();
        for x in expect {
            assert!(e.contains(x), "{extra}: {e}");
        }
    };
    bad("rate = 0.0\n", &["communication.rate", "(0,"]);
    bad(
        "rate = 2000.0\n",
        &["communication.rate", "one message per step"],
    );
    bad("latency = 2.5\n", &["communication.latency", "[0, 2)"]);
    bad("latency = 0.1\njitter = 0.2\n", &["communication.jitter"]);
    bad("loss = 1.5\n", &["communication.loss", "[0, 1]"]);
    bad("range = -1.0\n", &["communication.range"]);
    bad("topology = \"nearest\"\n", &["communication.k"]);
    bad(
        "topology = { edges = [[0, 1], [1, 2]] }\n",
        &[
            "communication.topology.edges[1][1]",
            "= 2 names no agent",
            "[0, 1]",
        ],
    );
}

/// Every step's message agent 0 holds from agent 1 when it was sent this very step,
/// with agent 1's estimated, true and planned positions at that step.
#[derive(Default)]
struct Heard(Vec<[crate::math::Vec3; 4]>);

impl Observer for Heard {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let Some(m) = step.link.and_then(|n| n.message(0, 1)) else {
            return Ok(());
        };
        if m.stamp == step.step {
            let s = &step.samples[1];
            // without sensing the vehicle knows its true state
            let est = step
                .sensed
                .get(1)
                .map_or(s.kin.position, |x| x.estimate.position);
            self.0.push([m.p, est, s.kin.position, s.desired.p]);
        }
        Ok(())
    }
}

/// The pair with GNSS-grade sensing (σ 1 m horizontal, 2 m vertical, 5 Hz, 100 ms) and
/// the EKF, every message delivered at once, broadcasting `what`.
fn heard(what: &str) -> Vec<[crate::math::Vec3; 4]> {
    let f = pair(&format!(
        "[sensors.imu]\n[sensors.position]\nkind = \"gnss\"\n[estimation]\nkind = \"ekf\"\n\
         [communication]\nrate = 100.0\nbroadcast = \"{what}\"\n"
    ));
    let mut world = World::new(f.world_setup());
    let mut h = Heard::default();
    run(&mut world, f.steps(), &mut [&mut h]).expect("runs");
    h.0
}

#[test]
fn broadcasting_the_estimate_sends_what_the_sender_believes_with_its_error() {
    let est = heard("estimate");
    // 3 s at 100 Hz: 301 messages, each sent at its step
    assert_eq!(est.len(), 301);
    let rms = |v: &[[crate::math::Vec3; 4]], a: usize, b: usize| {
        (v.iter().map(|x| (x[a] - x[b]).norm_squared()).sum::<f64>() / v.len() as f64).sqrt()
    };
    for x in &est {
        assert_eq!(
            x[0], x[1],
            "the message is the sender's estimate, bit for bit"
        );
    }
    // the received position carries the sender's estimate error: GNSS-grade, so
    // decimetres, against the truth; the sender's controller drives its estimate onto
    // its plan, so the message is nearer the plan than the vehicle is, yet not the plan
    let off_truth = rms(&est, 0, 2);
    let off_plan = rms(&est, 0, 3);
    eprintln!(
        "broadcast = estimate: received − true RMS {off_truth:.3} m, − planned {off_plan:.3} m"
    );
    assert!(off_truth > 0.05 && off_truth < 3.0, "{off_truth}");
    assert!(off_plan < off_truth && off_plan > 0.0, "{off_plan}");
    assert!(est.iter().all(|x| x[0] != x[3]), "never the plan itself");
    // the default sends the plan, bit for bit
    let plan = heard("plan");
    for x in &plan {
        assert_eq!(x[0], x[3], "the default message is the sender's plan");
    }
    assert!(
        rms(&plan, 0, 2) < off_truth,
        "the plan is closer to the truth than GNSS"
    );
}

#[test]
fn without_sensing_the_estimate_broadcast_is_the_true_state_on_both_kernels() {
    for kernel in [crate::sim::Kernel::Scalar, crate::sim::Kernel::Batched] {
        let mut f = pair("[communication]\nrate = 100.0\nbroadcast = \"estimate\"\n");
        f.simulation.kernel = kernel;
        let mut world = World::new(f.world_setup());
        assert_eq!(world.kernel().0, kernel);
        let mut h = Heard::default();
        run(&mut world, f.steps(), &mut [&mut h]).expect("runs");
        assert_eq!(h.0.len(), 301);
        for x in &h.0 {
            assert_eq!(x[0], x[2], "{kernel:?}: the message is the true position");
        }
        // and not the plan, which the vehicle lags on the accelerating start
        assert!(h.0.iter().any(|x| x[0] != x[3]), "{kernel:?}");
    }
}

/// Per step: the follower's ξ_r (position, velocity) and the leader's planned state.
#[derive(Default)]
struct Anchored(Vec<[crate::math::Vec3; 4]>);

impl Observer for Anchored {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        let (l, f) = (&step.samples[0], &step.samples[1]);
        self.0
            .push([f.reference.p, f.reference.v, l.desired.p, l.desired.v]);
        Ok(())
    }
}

/// The pair with the follower on what it received of the leader, then `link`.
fn on_received(link: &str) -> (ScenarioFile, Vec<[crate::math::Vec3; 4]>) {
    let mut f = pair(link);
    f.formation.reference = crate::scenario::FormationReference::Received;
    let mut world = World::new(f.world_setup());
    let mut a = Anchored::default();
    run(&mut world, f.steps(), &mut [&mut a]).expect("runs");
    (f, a.0)
}

#[test]
fn a_follower_on_the_received_leader_flies_its_plan_plus_the_offset() {
    let offset = crate::math::Vec3::new(3.0, 0.0, 0.0);
    let curve = pair("").world_setup().agents[0].reference.clone();
    // ideal link: the leader's planned state at the same instant
    let (_, ideal) = on_received("");
    let mut off_curve = 0.0f64;
    for (k, [rp, rv, lp, lv]) in ideal.iter().enumerate() {
        assert_eq!(*rp, lp + offset, "step {k}");
        assert_eq!(rv, lv, "step {k}");
        off_curve = off_curve.max((lp - curve.eval(k as f64 * 1e-3).p).norm());
    }
    // the pair repels, so the leader's plan is not the shared curve (the test could fail)
    assert!(off_curve > 1e-3, "{off_curve}");

    // 10 Hz, 100 ms, held: the message of step 100m arrives at step 100(m + 1) and is
    // flown until the next one; before the first, the follower holds its start
    let (f, held) = on_received("[communication]\nrate = 10.0\nlatency = 0.1\n");
    let start = f.start_positions()[1];
    for (k, [rp, rv, _, _]) in held.iter().enumerate() {
        if k < 100 {
            assert_eq!((*rp, *rv), (start, crate::math::Vec3::zeros()), "step {k}");
        } else {
            let stamp = 100 * (k / 100) - 100;
            let [_, _, lp, lv] = held[stamp];
            assert_eq!(
                *rp,
                lp + offset,
                "step {k}: the leader's plan of step {stamp}"
            );
            assert_eq!(*rv, lv, "step {k}");
        }
    }
    // extrapolated: moved on at the message's velocity for its age
    let (_, moved) =
        on_received("[communication]\nrate = 10.0\nlatency = 0.1\nhold = \"extrapolate\"\n");
    for (k, [rp, _, _, _]) in moved.iter().enumerate().skip(100) {
        let stamp = 100 * (k / 100) - 100;
        let [_, _, lp, lv] = moved[stamp];
        let want = lp + lv * ((k - stamp) as f64 * 1e-3) + offset;
        assert!((rp - want).norm() < 1e-12, "step {k}: {rp} vs {want}");
    }
}

#[test]
fn a_follower_that_hears_nothing_holds_its_start() {
    let (f, a) = on_received("[communication]\nloss = 1.0\n");
    let start = f.start_positions()[1];
    assert!(a
        .iter()
        .all(|x| x[0] == start && x[1] == crate::math::Vec3::zeros()));
    // while the leader flies on: 3 s at up to 1 m/s
    let travelled = (a.last().expect("steps")[2] - a[0][2]).norm();
    assert!(travelled > 1.5, "{travelled}");
}

#[test]
fn formation_reference_received_needs_a_planner_and_no_own_references() {
    let bad = |text: &str| Scenario::from_toml(text).expect_err(text).to_string();
    let e = bad("[formation]\noffsets = [[3.0, 0.0, 0.0]]\nreference = \"received\"\n");
    assert!(
        e.contains("formation.reference") && e.contains("[planner]"),
        "{e}"
    );
    let e = bad(
        "[formation]\noffsets = [[3.0, 0.0, 0.0]]\nreference = \"received\"\n\
         [[formation.references]]\nkind = \"hover\"\nposition = [0.0, 0.0, 0.0]\n[planner]\n",
    );
    assert!(e.contains("formation.references"), "{e}");
    let e = bad("[formation]\noffsets = [[3.0, 0.0, 0.0]]\nreference = \"heard\"\n[planner]\n");
    assert!(
        e.contains("formation.reference") && e.contains("received"),
        "{e}"
    );
    // and the batched kernel steps the shared reference only: the scalar one runs
    let mut f = pair("");
    f.formation.reference = crate::scenario::FormationReference::Received;
    f.simulation.kernel = crate::sim::Kernel::Batched;
    let w = World::new(f.world_setup());
    assert_eq!(w.kernel().0, crate::sim::Kernel::Scalar);
}
