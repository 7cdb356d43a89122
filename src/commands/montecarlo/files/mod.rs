//! The files of a certificate: `samples.csv`, `montecarlo.json`, `comparison.json`, the
//! worst samples as scenario files, and the shard format that `merge` reads back. Every
//! number is written in Rust's shortest round-trip form, so a merge of shards reads back
//! exactly the numbers an unsharded run holds and writes the same bytes.

mod samples;
mod shards;
mod worst;

pub(super) use shards::{read_shards, write_shard};

use samples::write_samples;
use worst::write_worst;

use super::{axes, distribution, figure, Plan};
use crate::output::write_json;
use crate::Failure;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use skyform::montecarlo::{bin_edges, pair_counts, PairCounts, PositionError, SampleResult, Tally};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `run.json`: what the certificate was computed from (besides `scenario.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct RunInfo {
    scenario: String,
    seed: u64,
    samples: u64,
    set: Vec<String>,
    variants: Vec<String>,
}

/// `montecarlo.json`.
#[derive(Serialize)]
struct McFile<'a> {
    scenario: &'a str,
    variant: &'a str,
    seed: u64,
    position_error: PositionError,
    #[serde(flatten)]
    tally: &'a Tally,
    /// Random encounters only.
    #[serde(skip_serializing_if = "Option::is_none")]
    encounters: Option<skyform::montecarlo::EncounterRates>,
}

/// One variant's line of `comparison.json`.
#[derive(Serialize)]
struct VariantRate<'a> {
    name: &'a str,
    samples: u64,
    within_bound: u64,
    rate: f64,
    wilson95: [f64; 2],
    bound: f64,
    rate99_up_to_e0: Option<f64>,
    /// The same judgement for every variant.
    yardstick: &'a skyform::montecarlo::YardstickTally,
}

/// One pair of `comparison.json`: on how many samples each wins.
#[derive(Serialize)]
struct Pair<'a> {
    first: &'a str,
    second: &'a str,
    #[serde(flatten)]
    counts: PairCounts,
}

#[derive(Serialize)]
struct Comparison<'a> {
    scenario: &'a str,
    seed: u64,
    samples: u64,
    variants: Vec<VariantRate<'a>>,
    pairs: Vec<Pair<'a>>,
}

/// The result of a certificate: each variant's tally.
pub(crate) struct Certificate {
    /// (variant, tally) in file order.
    pub(crate) variants: Vec<(String, Tally)>,
}

fn pct(x: f64) -> String {
    format!("{:.1} %", 100.0 * x)
}

impl Certificate {
    /// A printable summary.
    pub(crate) fn table(&self) -> String {
        let mut s = String::from(
            "variant              samples  completed  lost  crashed  diverged  within  rate     wilson 95 %         bound   rate >= 99 % up to e0\n",
        );
        for (name, t) in &self.variants {
            let _ = writeln!(
                s,
                "{name:<20} {:>7} {:>10} {:>5} {:>8} {:>9} {:>7}  {:<8} [{:.3}, {:.3}]      {:>5} s  {}",
                t.samples,
                t.completed,
                t.lost,
                t.crashed,
                t.diverged,
                t.within_bound,
                pct(t.rate),
                t.wilson95[0],
                t.wilson95[1],
                crate::report::sig3(t.bound),
                t.rate99_up_to_e0
                    .map_or("— (first bin below 99 %)".to_string(), |e| format!(
                        "{e:.3} m"
                    ))
            );
        }
        if let Some((_, first)) = self.variants.first() {
            let y = first.yardstick.yardstick;
            let _ = writeln!(
                s,
                "\none yardstick for every variant: settled to {} m by {} s, and the 95th-percentile |P - xi_d| after {} s\n\
                 variant              settled  rate     wilson 95 %         p95 error: median   p95 over samples",
                y.tolerance, y.time, y.time
            );
            let m = |x: Option<f64>| x.map_or("diverged".to_string(), |x| format!("{x:.4} m"));
            for (name, t) in &self.variants {
                let y = &t.yardstick;
                let _ = writeln!(
                    s,
                    "{name:<20} {:>7}  {:<8} [{:.3}, {:.3}]      {:>17}   {:>16}",
                    y.settled,
                    pct(y.rate),
                    y.wilson95[0],
                    y.wilson95[1],
                    m(y.error_p95_median),
                    m(y.error_p95_p95),
                );
            }
        }
        s
    }
}

fn variant_dir(dir: &Path, plan: &Plan, v: usize) -> PathBuf {
    if plan.has_variants {
        dir.join(&plan.variants[v].name)
    } else {
        dir.to_path_buf()
    }
}

fn create(dir: &Path) -> Result<(), Failure> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create {}", dir.display()))
        .map_err(Failure::from)
}

fn header(plan: &Plan, v: usize) -> Vec<String> {
    skyform::montecarlo::columns(&plan.variants[v].drawer)
}

fn run_info(plan: &Plan) -> RunInfo {
    RunInfo {
        scenario: plan.name.clone(),
        seed: plan.seed,
        samples: plan.samples,
        set: plan.set.clone(),
        variants: plan.variants.iter().map(|v| v.name.clone()).collect(),
    }
}

/// What every result directory holds besides the rows: the inputs.
fn write_inputs(dir: &Path, plan: &Plan) -> Result<(), Failure> {
    std::fs::write(dir.join("scenario.toml"), &plan.text).context("cannot write scenario.toml")?;
    write_json(&dir.join("run.json"), &run_info(plan))?;
    Ok(())
}

/// Writes the whole certificate from all rows (per variant, sorted by sample).
pub(super) fn finalize(
    dir: &Path,
    plan: &Plan,
    rows: &[Vec<SampleResult>],
) -> Result<Certificate, Failure> {
    write_inputs(dir, plan)?;
    let edges = bin_edges(&plan.spec.position_error, plan.spec.bins);
    let mut variants = Vec::new();
    for (v, rows) in rows.iter().enumerate() {
        let vp = &plan.variants[v];
        let vdir = variant_dir(dir, plan, v);
        create(&vdir)?;
        write_samples(&vdir.join("samples.csv"), &header(plan, v), rows)?;
        let bound = vp.drawer.base().bounds().position;
        let tally = Tally::new(rows, &edges, bound, plan.yardstick);
        write_json(
            &vdir.join("montecarlo.json"),
            &McFile {
                scenario: &plan.name,
                variant: &vp.name,
                seed: plan.seed,
                position_error: plan.spec.position_error,
                tally: &tally,
                encounters: vp
                    .drawer
                    .encounter()
                    .then(|| skyform::montecarlo::EncounterRates::of(rows))
                    .flatten(),
            },
        )?;
        write_worst(&vdir, plan, v, rows)?;
        variants.push((vp.name.clone(), tally));
    }
    if plan.has_variants {
        let mut pairs = Vec::new();
        for a in 0..rows.len() {
            for b in a + 1..rows.len() {
                pairs.push(Pair {
                    first: &plan.variants[a].name,
                    second: &plan.variants[b].name,
                    counts: pair_counts(&rows[a], &rows[b]),
                });
            }
        }
        let comparison = Comparison {
            scenario: &plan.name,
            seed: plan.seed,
            samples: plan.samples,
            variants: variants
                .iter()
                .map(|(name, t)| VariantRate {
                    name,
                    samples: t.samples,
                    within_bound: t.within_bound,
                    rate: t.rate,
                    wilson95: t.wilson95,
                    bound: t.bound,
                    rate99_up_to_e0: t.rate99_up_to_e0,
                    yardstick: &t.yardstick,
                })
                .collect(),
            pairs,
        };
        write_json(&dir.join("comparison.json"), &comparison)?;
    }
    figure::success_vs_e0(dir, &plan.name, &variants).map_err(Failure::from)?;
    if let Some(first) = plan.variants.first().filter(|v| !v.drawer.encounter()) {
        let by_variant: Vec<(String, &[SampleResult])> = plan
            .variants
            .iter()
            .zip(rows)
            .map(|(v, r)| (v.name.clone(), &r[..]))
            .collect();
        axes::success_vs_axes(
            dir,
            &plan.name,
            first.drawer.columns(),
            &by_variant,
            plan.yardstick,
        )
        .map_err(Failure::from)?;
        distribution::error_distribution(dir, &plan.name, &by_variant, plan.yardstick)
            .map_err(Failure::from)?;
    }
    Ok(Certificate { variants })
}
