//! Monte Carlo throughput (divan): sample-runs of the §4.1 certificate per second, the
//! whole per-sample pipeline (draw, scenario copy, validation, world, run with the
//! settling observer, row) against the bare simulation of the same sample files (world
//! and executor, no observer). The difference is the work outside the simulation.
//!
//! `cargo bench --bench montecarlo` — results in docs/performance.md.

use divan::counter::ItemsCount;
use divan::Bencher;
use skyform::montecarlo::{fly, Drawer, SampleResult, Yardstick};
use skyform::scenario::{Scenario, ScenarioFile};
use skyform::sim::{run, World};

fn main() {
    divan::main();
}

const CERTIFICATE: &str = include_str!("../scenarios/montecarlo-4.1.toml");

/// Samples 0..16 of the certificate's seed (e0 from 0.01 to 20 m, some diverging).
const SAMPLES: u64 = 16;

fn drawer(variant: &str) -> (Drawer, u64, Yardstick) {
    let s = Scenario::from_toml(CERTIFICATE).expect("shipped certificate is valid");
    let v = s
        .variants
        .iter()
        .find(|v| v.name == variant)
        .expect("variant of the certificate");
    let spec = v.file.montecarlo.clone().expect("[montecarlo] table");
    let yardstick = spec.yardstick.resolve(&s);
    (Drawer::new(&spec, &v.file), spec.seed, yardstick)
}

const VARIANTS: [&str; 3] = ["ptsmc-robust", "ptsmc-faithful", "ftsmc"];

/// Everything a sample-run of `skyform montecarlo` does in the core, 16 samples per
/// iteration.
#[divan::bench(args = VARIANTS, sample_count = 10, sample_size = 1)]
fn pipeline_16_samples(b: Bencher, variant: &str) {
    let (d, seed, yardstick) = drawer(variant);
    b.counter(ItemsCount::new(SAMPLES as usize))
        .bench_local(|| {
            (0..SAMPLES)
                .map(|i| {
                    let draw = d.draw(seed, i);
                    let file = d.apply(&draw);
                    file.validate().expect("valid draw");
                    let flight = fly(&file, yardstick, &mut []).expect("no observer errors");
                    SampleResult::new(draw, &flight)
                })
                .filter(|r| r.within_bound)
                .count()
        });
}

/// The same 16 sample files flown bare: world construction and executor only.
#[divan::bench(args = VARIANTS, sample_count = 10, sample_size = 1)]
fn bare_simulation_16_samples(b: Bencher, variant: &str) {
    let (d, seed, _) = drawer(variant);
    let files: Vec<ScenarioFile> = (0..SAMPLES).map(|i| d.apply(&d.draw(seed, i))).collect();
    b.counter(ItemsCount::new(SAMPLES as usize))
        .bench_local(|| {
            files
                .iter()
                .map(|f| {
                    let mut w = World::new(f.world_setup());
                    run(&mut w, f.steps(), &mut []).expect("no observers")
                })
                .count()
        });
}
