//! The files of a certificate: `samples.csv`, `montecarlo.json`, `comparison.json`, the
//! worst samples as scenario files, and the shard format that `merge` reads back. Every
//! number is written in Rust's shortest round-trip form, so a merge of shards reads back
//! exactly the numbers an unsharded run holds and writes the same bytes.

use super::{axes, distribution, figure, Plan};
use crate::output::write_json;
use crate::Failure;
use anyhow::{anyhow, Context};
use serde::{Deserialize, Serialize};
use skyform::metrics::RunOutcome;
use skyform::montecarlo::{
    bin_edges, pair_counts, worst_order, PairCounts, PositionError, SampleResult, Tally,
};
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

/// `shard.json` of a partial result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct ShardInfo {
    shard: u64,
    of: u64,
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

fn write_samples(path: &Path, header: &[String], rows: &[SampleResult]) -> Result<(), Failure> {
    let err = |e: csv::Error| Failure::from(anyhow!("cannot write {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(header).map_err(err)?;
    for r in rows {
        let mut rec: Vec<String> = vec![
            r.sample.to_string(),
            r.e0.to_string(),
            r.outcome.as_str().to_string(),
            r.settling_time.map_or(String::new(), |s| s.to_string()),
            r.within_bound.to_string(),
            r.miss_distance.to_string(),
            r.yardstick_settled.to_string(),
            // empty when the sample diverged (NaN), as settling_time
            match r.error_p95.is_nan() {
                true => String::new(),
                false => r.error_p95.to_string(),
            },
        ];
        rec.extend(r.values.iter().map(f64::to_string));
        match &r.divergence {
            Some((t, q)) => rec.extend([t.to_string(), q.clone()]),
            None => rec.extend([String::new(), String::new()]),
        }
        if header.last().map(String::as_str)
            == skyform::montecarlo::ENCOUNTER_COLUMNS.last().copied()
        {
            match &r.avoidance {
                Some(a) => rec.extend([
                    a.deadlocked.to_string(),
                    a.captured.to_string(),
                    a.violations.to_string(),
                    a.crashed.to_string(),
                    a.min_separation.map_or(String::new(), |d| d.to_string()),
                    a.mean_delay.to_string(),
                    a.path_overhead.to_string(),
                ]),
                None => rec.extend(std::iter::repeat_n(
                    String::new(),
                    skyform::montecarlo::ENCOUNTER_COLUMNS.len(),
                )),
            }
        }
        w.write_record(&rec).map_err(err)?;
    }
    w.flush()
        .map_err(|e| Failure::from(anyhow!("cannot write {}: {e}", path.display())))
}

fn read_samples(path: &Path, header: &[String]) -> Result<Vec<SampleResult>, Failure> {
    let bad = |m: String| Failure::input(anyhow!("{}: {m}", path.display()));
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let h: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if h != header {
        return Err(bad(format!(
            "columns {h:?} differ from the scenario's {header:?}; shards must come from the same scenario"
        )));
    }
    let f = |s: &str, what: &str| -> Result<f64, Failure> {
        s.parse()
            .map_err(|_| bad(format!("`{s}` in column {what} is not a number")))
    };
    let encounter =
        header.last().map(String::as_str) == skyform::montecarlo::ENCOUNTER_COLUMNS.last().copied();
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let n = rec.len()
            - if encounter {
                skyform::montecarlo::ENCOUNTER_COLUMNS.len()
            } else {
                0
            };
        let count = |k: usize| -> Result<usize, Failure> {
            rec[k].parse().map_err(|_| {
                bad(format!(
                    "`{}` in column {} is not a count",
                    &rec[k], header[k]
                ))
            })
        };
        let avoidance = match encounter && !rec[n].is_empty() {
            false => None,
            true => Some(skyform::montecarlo::Avoidance {
                deadlocked: count(n)?,
                captured: count(n + 1)?,
                violations: count(n + 2)?,
                crashed: count(n + 3)?,
                min_separation: match &rec[n + 4] {
                    "" => None,
                    s => Some(f(s, "min_separation")?),
                },
                mean_delay: f(&rec[n + 5], "mean_delay")?,
                path_overhead: f(&rec[n + 6], "path_overhead")?,
            }),
        };
        let sample = rec[0]
            .parse()
            .map_err(|_| bad(format!("`{}` is not a sample index", &rec[0])))?;
        let Some(outcome) = RunOutcome::parse(&rec[2]) else {
            return Err(bad(format!(
                "unknown status `{}`; allowed completed, lost, crashed, diverged",
                &rec[2]
            )));
        };
        rows.push(SampleResult {
            sample,
            e0: f(&rec[1], "e0")?,
            outcome,
            miss_distance: f(&rec[5], "miss_distance")?,
            settling_time: match &rec[3] {
                "" => None,
                s => Some(f(s, "settling_time")?),
            },
            within_bound: &rec[4] == "true",
            yardstick_settled: &rec[6] == "true",
            error_p95: match &rec[7] {
                "" => f64::NAN,
                s => f(s, "error_p95")?,
            },
            values: (8..n - 2)
                .map(|k| f(&rec[k], &header[k]))
                .collect::<Result<_, _>>()?,
            divergence: match &rec[n - 2] {
                "" => None,
                t => Some((f(t, "divergence_t")?, rec[n - 1].to_string())),
            },
            avoidance,
        });
    }
    Ok(rows)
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

/// Writes the partial result of shard k of m.
pub(super) fn write_shard(
    dir: &Path,
    plan: &Plan,
    k: u64,
    m: u64,
    rows: &[Vec<SampleResult>],
) -> Result<(), Failure> {
    write_inputs(dir, plan)?;
    write_json(&dir.join("shard.json"), &ShardInfo { shard: k, of: m })?;
    for (v, rows) in rows.iter().enumerate() {
        let vdir = variant_dir(dir, plan, v);
        create(&vdir)?;
        write_samples(&vdir.join("samples.csv"), &header(plan, v), rows)?;
    }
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

/// `worst/sample-<i>.toml`: the worst samples as standalone scenario files.
fn write_worst(vdir: &Path, plan: &Plan, v: usize, rows: &[SampleResult]) -> Result<(), Failure> {
    let worst = worst_order(rows, plan.spec.worst as usize);
    if worst.is_empty() {
        return Ok(());
    }
    let wdir = vdir.join("worst");
    create(&wdir)?;
    let vp = &plan.variants[v];
    for i in worst {
        let r = &rows[i];
        let mut file = vp.drawer.apply(&vp.drawer.draw(plan.seed, r.sample));
        file.description = Some(format!(
            "sample {} of `skyform montecarlo` (seed {}) of {}, variant {}",
            r.sample, plan.seed, plan.name, vp.name
        ));
        let class = r.outcome.as_str();
        let miss = r.miss_distance;
        let outcome = match (&r.divergence, r.settling_time) {
            (Some((t, q)), _) => format!("diverged at t = {t} s ({q})"),
            (None, Some(s)) => format!(
                "{class} (misses its plan by {miss} m after the bound), settling time {s} s"
            ),
            (None, None) => {
                format!("{class} (misses its plan by {miss} m after the bound), never settled")
            }
        };
        let body = toml::to_string(&file)
            .map_err(|e| Failure::from(anyhow!("cannot write sample {} as TOML: {e}", r.sample)))?;
        let text = format!(
            "# Monte Carlo sample {} (e0 = {} m): {outcome}.\n# `skyform run` on this file reproduces it.\n{body}",
            r.sample, r.e0
        );
        let path = wdir.join(format!("sample-{}.toml", r.sample));
        std::fs::write(&path, text).with_context(|| format!("cannot write {}", path.display()))?;
        // flown again beside its scenario file, with its replay (docs/viewer.md)
        let sample = skyform::scenario::Variant {
            name: vp.name.clone(),
            file,
        };
        let sdir = wdir.join(format!("sample-{}", r.sample));
        let label = format!("{}/sample-{}", vp.name, r.sample);
        crate::commands::view::fly_and_replay(&sdir, &plan.name, &sample, &label)?;
    }
    Ok(())
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read {} (is it a shard directory?)", path.display()))
        .map_err(Failure::input)?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a shard's file", path.display()))
        .map_err(Failure::input)
}

/// Reads shard directories back: the plan and every row, checked for consistency.
pub(super) fn read_shards(dirs: &[PathBuf]) -> Result<(Plan, Vec<Vec<SampleResult>>), Failure> {
    let bad = |m: String| Failure::input(anyhow!("merge: {m}"));
    let mut shards = Vec::new();
    for d in dirs {
        let info: RunInfo = read_json(&d.join("run.json"))?;
        let shard: ShardInfo = read_json(&d.join("shard.json"))?;
        let text = std::fs::read_to_string(d.join("scenario.toml"))
            .with_context(|| format!("cannot read {}", d.join("scenario.toml").display()))
            .map_err(Failure::input)?;
        shards.push((d, info, shard, text));
    }
    let (d0, info0, shard0, text0) = &shards[0];
    for (d, info, shard, text) in &shards[1..] {
        let what = if text != text0 {
            Some("scenario (scenario.toml)")
        } else if info.seed != info0.seed {
            Some("seed")
        } else if info.samples != info0.samples {
            Some("samples")
        } else if info.set != info0.set {
            Some("--set")
        } else if shard.of != shard0.of {
            Some("shard count M")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(bad(format!(
                "{} and {} differ in {what}; only shards of one run (same scenario, --set, seed, samples and M) can be merged",
                d0.display(),
                d.display()
            )));
        }
    }
    let m = shard0.of;
    let mut seen = vec![None; m as usize];
    for (d, _, shard, _) in &shards {
        if shard.shard >= m {
            return Err(bad(format!(
                "{}: shard {} is out of range; allowed 0 <= K < M = {m}",
                d.display(),
                shard.shard
            )));
        }
        if let Some(prev) = seen[shard.shard as usize].replace(*d) {
            return Err(bad(format!(
                "shard {} is given twice ({} and {}); give each shard 0..{} once",
                shard.shard,
                prev.display(),
                d.display(),
                m - 1
            )));
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(bad(format!(
            "shard {k} of {m} is missing; give each shard 0..{} once",
            m - 1
        )));
    }
    let path = d0.join("scenario.toml");
    let plan = Plan::new(
        &path,
        &info0.scenario,
        text0.clone(),
        info0.set.clone(),
        Some(info0.seed),
        Some(info0.samples),
    )?;
    let mut rows = vec![Vec::new(); plan.variants.len()];
    for (d, _, _, _) in &shards {
        for (v, out) in rows.iter_mut().enumerate() {
            let p = variant_dir(d, &plan, v).join("samples.csv");
            out.extend(read_samples(&p, &header(&plan, v))?);
        }
    }
    for out in &mut rows {
        out.sort_by_key(|r| r.sample);
        let ok = out.len() as u64 == plan.samples
            && out.iter().enumerate().all(|(i, r)| r.sample == i as u64);
        if !ok {
            return Err(bad(format!(
                "the shards hold {} rows, not samples 0..{} once each",
                out.len(),
                plan.samples
            )));
        }
    }
    Ok((plan, rows))
}
