//! Throughput benchmarks (divan): quadrotor-steps per second.
//!
//! `cargo bench` — results and their reading are in docs/performance.md.

use divan::counter::ItemsCount;
use divan::Bencher;
use skyform::scenario::Scenario;
use skyform::sim::{run, World, WorldSetup};

fn main() {
    divan::main();
}

fn setup(text: &str) -> (WorldSetup, u64) {
    let s = Scenario::from_toml(text).expect("valid bench scenario");
    let f = &s.variants[0].file;
    (f.world_setup(), f.steps())
}

/// The §4.2 scenario; its second variant is RBF-PTSMC.
const PAPER_42: &str = include_str!("../scenarios/paper-4.2.toml");

/// One quadrotor, RBF-PTSMC, dt = 1 ms: 1 000 steps per iteration, on the paper model
/// with RK4 (the headline number), on the rigid-body plant, and with adaptive
/// Dormand–Prince.
#[divan::bench(args = ["paper-rk4", "rigid-body-rk4", "paper-dopri5"])]
fn single_rbf_ptsmc_1000_steps(b: Bencher, case: &str) {
    let (model, integrator) = case.rsplit_once('-').expect("model-integrator");
    let ov = [
        (
            "vehicle.model".to_string(),
            toml::Value::String(model.into()),
        ),
        (
            "simulation.integrator".to_string(),
            toml::Value::String(integrator.into()),
        ),
    ];
    let scenario = Scenario::from_toml_with(PAPER_42, &ov).expect("valid");
    let mut s = scenario.variants[1].file.world_setup();
    s.parallel = false;
    b.counter(ItemsCount::new(1000usize))
        .with_inputs(|| {
            let mut w = World::new(s.clone());
            w.evaluate().expect("finite");
            w.advance();
            w
        })
        .bench_local_refs(|w| {
            for _ in 0..1000 {
                w.evaluate().expect("finite");
                w.advance();
            }
        });
}

/// The whole §4.1 run: 20 s simulated (20 001 samples), metrics observer attached.
#[divan::bench]
fn paper_41_full_run(b: Bencher) {
    let text = include_str!("../scenarios/paper-4.1-ptsmc.toml");
    let s = Scenario::from_toml(text).expect("valid");
    let f = s.variants[0].file.clone();
    b.counter(ItemsCount::new(f.steps() as usize)).bench(|| {
        let mut w = World::new(f.world_setup());
        let mut m = skyform::metrics::MetricsObserver::new(f.metrics, f.bounds(), None);
        run(&mut w, f.steps(), &mut [&mut m]).expect("runs")
    });
}

/// A vertical lattice of n agents (spacing 4.5 m, inside the 5 m repulsion range, so
/// neighbours interact) flying +y towards a field of 20 obstacles, RBF-PTSMC with a
/// constant z disturbance.
fn swarm(n_side: [u64; 3], parallel: bool, kernel: &str) -> WorldSetup {
    lattice(n_side, parallel, kernel, true)
}

/// The lattice of [`swarm`], with or without the planner (without: every agent tracks
/// its own offset reference, controllers only).
fn lattice(n_side: [u64; 3], parallel: bool, kernel: &str, planner: bool) -> WorldSetup {
    let planner = if planner { "[planner]" } else { "" };
    let mut text = format!(
        r#"
[simulation]
parallel = {parallel}
kernel = "{kernel}"
[reference]
kind = "line"
velocity = [0.0, 1.0, 0.0]
[formation.lattice]
count = [{}, {}, {}]
spacing = 4.5
{planner}
[controller.estimator]
kind = "rbf"
[[disturbance]]
kind = "constant"
value = 1.0
"#,
        n_side[0], n_side[1], n_side[2]
    );
    for k in 0..if planner.is_empty() { 0 } else { 20 } {
        text.push_str(&format!(
            "[[obstacles]]\ncenter = [{}.0, {}.0, {}.0]\nradius = 4.0\n",
            (k * 37) % (4 * n_side[0]),
            40 + (k * 13) % 50,
            (k * 7) % (4 * n_side[2])
        ));
    }
    setup(&text).0
}

const SIZES: [[u64; 3]; 5] = [
    [3, 1, 1],
    [10, 1, 10],
    [32, 1, 32],
    [100, 1, 100],
    [317, 1, 316],
];

fn bench_swarm(b: Bencher, side: [u64; 3], parallel: bool, kernel: &str) {
    bench_world(b, side, swarm(side, parallel, kernel));
}

fn bench_world(b: Bencher, side: [u64; 3], s: WorldSetup) {
    let n = (side[0] * side[1] * side[2]) as usize;
    let steps = (200_000 / n).clamp(2, 1000);
    b.counter(ItemsCount::new(n * steps))
        .with_inputs(|| {
            let mut w = World::new(s.clone());
            w.evaluate().expect("finite");
            w.advance();
            w
        })
        .bench_local_refs(|w| {
            for _ in 0..steps {
                w.evaluate().expect("finite");
                w.advance();
            }
        });
}

/// Formation throughput on one thread: agent-steps per second.
#[divan::bench(args = SIZES, sample_count = 10)]
fn swarm_serial(b: Bencher, side: [u64; 3]) {
    bench_swarm(b, side, false, "scalar");
}

/// The same on the batched kernel.
#[divan::bench(args = SIZES, sample_count = 10)]
fn swarm_serial_batched(b: Bencher, side: [u64; 3]) {
    bench_swarm(b, side, false, "batched");
}

/// 1 024 agents without the planner, one thread: the control chain and RK4 only, where
/// the kernel is most of the work.
#[divan::bench(args = ["scalar", "batched"], sample_count = 10)]
fn lattice_1024_no_planner(b: Bencher, kernel: &str) {
    bench_world(b, [32, 1, 32], lattice([32, 1, 32], false, kernel, false));
}

/// One quadrotor (§4.2 RBF-PTSMC), 1 000 steps, on each kernel: the batched kernel
/// fills one of its eight lanes.
#[divan::bench(args = ["scalar", "batched"], sample_count = 10)]
fn single_kernel(b: Bencher, kernel: &str) {
    let ov = [(
        "simulation.kernel".to_string(),
        toml::Value::String(kernel.into()),
    )];
    let scenario = Scenario::from_toml_with(PAPER_42, &ov).expect("valid");
    let mut s = scenario.variants[1].file.world_setup();
    s.parallel = false;
    b.counter(ItemsCount::new(1000usize))
        .with_inputs(|| World::new(s.clone()))
        .bench_local_refs(|w| {
            for _ in 0..1000 {
                w.evaluate().expect("finite");
                w.advance();
            }
        });
}

/// Formation throughput on all threads (rayon); results are identical to serial.
#[divan::bench(args = SIZES, sample_count = 10)]
fn swarm_parallel(b: Bencher, side: [u64; 3]) {
    bench_swarm(b, side, true, "scalar");
}

/// The same on the batched kernel.
#[divan::bench(args = SIZES, sample_count = 10)]
fn swarm_parallel_batched(b: Bencher, side: [u64; 3]) {
    bench_swarm(b, side, true, "batched");
}
