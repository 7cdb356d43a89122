//! `skyform montecarlo`: random samples of a scenario (every variant on the same draws)
//! flown in parallel, the rate within the settling bound with Wilson intervals, per e0 bin;
//! `--shard K/M` and `merge` split one certificate over cluster jobs. The science (draws,
//! judging, statistics) is `skyform::montecarlo`; this module owns files and progress.

mod axes;
pub(crate) mod certificate;
mod distribution;
pub(crate) mod figure;
mod files;
mod table;

use super::{default_out, parse, parse_assignment, parse_value, set_progress, set_threads, stem};
use crate::args::{MonteCarloArgs, MonteCarloCommand};
use crate::output::{progress_mode, AtomicDir, Interrupt};
use crate::Failure;
use anyhow::{anyhow, Context};
use rayon::prelude::*;
use skyform::montecarlo::{
    checked_draw, fly, spec_for, Drawer, MonteCarloFile, SampleResult, Yardstick,
};
use skyform::sim::SimError;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Runs `skyform montecarlo …`; returns the exit code.
pub fn dispatch(args: MonteCarloArgs) -> Result<u8, Failure> {
    match args.merge {
        Some(MonteCarloCommand::Merge { dirs, output }) => {
            set_threads(output.threads)?;
            set_progress(&output)?;
            merge(&dirs, output.out, output.force)
        }
        None => {
            set_threads(args.output.threads)?;
            set_progress(&args.output)?;
            let started = Instant::now();
            let path = args.scenario.expect("clap requires SCENARIO");
            let text = std::fs::read_to_string(&path)
                .with_context(|| format!("cannot read scenario file {}", path.display()))
                .map_err(Failure::input)?;
            let plan = Plan::new(&path, &stem(&path), text, args.set, args.seed, args.samples)?;
            if args.shard.is_some() && !args.readme.is_empty() {
                return Err(Failure::input(anyhow!(
                    "--readme needs the whole certificate: write it from `skyform montecarlo \
                     merge`'s table.md, not from a --shard"
                )));
            }
            let targets = table::read_targets(&args.readme, &plan.name)?;
            let default = match args.shard {
                Some((k, m)) => format!("{}-shard-{k}-of-{m}", folder_name(&stem(&path))),
                None => folder_name(&stem(&path)),
            };
            let out = default_out(args.output.out, &default);
            let dir = AtomicDir::create(&out, args.output.force).map_err(Failure::input)?;
            let (k, m) = args.shard.unwrap_or((0, 1));
            let (rows, timing) = plan.fly(k, m)?;
            let certificate = if args.shard.is_some() {
                files::write_shard(dir.path(), &plan, k, m, &rows)?;
                None
            } else {
                let c = files::finalize(dir.path(), &plan, &rows)?;
                let markdown = table::markdown(&plan.name, plan.seed, &c);
                table::write(dir.path(), &markdown)?;
                Some((c, markdown))
            };
            let final_path = dir.commit()?;
            if let Some((_, markdown)) = &certificate {
                table::splice_into(&targets, &plan.name, markdown)?;
            }
            // everything but the parallel loop: parsing, checks of the draws, files
            timing.report(started.elapsed().as_secs_f64() - timing.wall);
            if let Some((c, _)) = certificate {
                println!("{}", c.table());
            } else {
                println!(
                    "shard {k}/{m}: {} samples",
                    rows.first().map_or(0, Vec::len)
                );
            }
            println!("results written to {}", final_path.display());
            Ok(0)
        }
    }
}

/// One variant of the certificate.
pub(crate) struct VariantPlan {
    /// Variant name ("default" without variants).
    pub(crate) name: String,
    /// Its draws.
    pub(crate) drawer: Drawer,
}

/// What a certificate is computed from; identical in every shard.
pub(crate) struct Plan {
    /// Scenario name (the file's `name`, else the file stem).
    pub(crate) name: String,
    /// The scenario text as read.
    pub(crate) text: String,
    /// The `--set` assignments as given.
    pub(crate) set: Vec<String>,
    /// Seed of the draws.
    pub(crate) seed: u64,
    /// Number of samples.
    pub(crate) samples: u64,
    /// The draw specification (flags applied).
    pub(crate) spec: MonteCarloFile,
    /// What every variant is judged by besides its own bound.
    pub(crate) yardstick: Yardstick,
    /// The file declares `[[variants]]`.
    pub(crate) has_variants: bool,
    /// The variants in file order.
    pub(crate) variants: Vec<VariantPlan>,
}

fn invalid(path: &Path, lines: Vec<String>) -> Failure {
    Failure::input(anyhow!(
        "invalid scenario\n{}",
        lines
            .iter()
            .map(|l| format!("{}: {l}", path.display()))
            .collect::<Vec<_>>()
            .join("\n")
    ))
}

impl Plan {
    /// Validates the scenario text, its `[montecarlo]` table (or the default) and the flags.
    pub(crate) fn new(
        path: &Path,
        file_stem: &str,
        text: String,
        set: Vec<String>,
        seed: Option<u64>,
        samples: Option<u64>,
    ) -> Result<Self, Failure> {
        let mut overrides = Vec::new();
        for s in &set {
            let (k, v) = parse_assignment(s)?;
            let value = parse_value(&k, &v)?;
            overrides.push((k, value));
        }
        let scenario = parse(path, &text, &overrides)?;
        let spec = spec_for(&scenario, seed, samples).map_err(|p| invalid(path, p))?;
        let yardstick = spec.yardstick.resolve(&scenario);
        let name = if scenario.name.is_empty() {
            file_stem.to_string()
        } else {
            scenario.name.clone()
        };
        let variants = scenario
            .variants
            .iter()
            .map(|v| VariantPlan {
                name: v.name.clone(),
                drawer: Drawer::new(&spec, &v.file),
            })
            .collect();
        Ok(Self {
            name,
            text,
            set,
            seed: spec.seed,
            samples: spec.samples,
            spec,
            yardstick,
            has_variants: scenario.has_variants,
            variants,
        })
    }

    /// The samples of shard k of m.
    fn indices(&self, k: u64, m: u64) -> impl Iterator<Item = u64> {
        (k..self.samples).step_by(m as usize)
    }

    /// Checks every drawn sample file before anything is flown.
    fn check_draws(&self, k: u64, m: u64) -> Result<(), Failure> {
        let indices: Vec<u64> = self.indices(k, m).collect();
        // the first invalid sample (lowest index), whatever the thread count
        let bad = indices.par_iter().find_map_first(|&i| {
            self.variants
                .iter()
                .find_map(|v| checked_draw(&v.drawer, &v.name, self.seed, i).err())
        });
        match bad {
            None => Ok(()),
            Some(m) => Err(Failure::input(anyhow!(m))),
        }
    }

    /// Flies shard k of m; rows per variant, sorted by sample.
    fn fly(&self, k: u64, m: u64) -> Result<(Vec<Vec<SampleResult>>, Timing), Failure> {
        self.check_draws(k, m)?;
        let started = Instant::now();
        let indices: Vec<u64> = self.indices(k, m).collect();
        let runs = indices.len() as u64 * self.variants.len() as u64;
        let progress = Progress::new(runs);
        let sim_ns = AtomicU64::new(0);
        let total_ns = AtomicU64::new(0);
        let per_sample: Vec<Vec<SampleResult>> = indices
            .par_iter()
            .map(|&i| {
                self.variants
                    .iter()
                    .map(|v| {
                        let t0 = Instant::now();
                        let draw = v.drawer.draw(self.seed, i);
                        let file = v.drawer.apply(&draw);
                        let t1 = Instant::now();
                        let flight = fly(&file, self.yardstick, &mut [&mut Interrupt]).map_err(
                            |e| match e {
                                SimError::Interrupted => Failure {
                                    code: crate::output::interrupt_code(),
                                    error: anyhow!("interrupted; no results were kept"),
                                },
                                e => {
                                    Failure::from(anyhow!(e).context(format!("sample {i} failed")))
                                }
                            },
                        )?;
                        sim_ns.fetch_add(t1.elapsed().as_nanos() as u64, Ordering::Relaxed);
                        let row = SampleResult::new(draw, &flight);
                        progress.add(row.within_bound);
                        total_ns.fetch_add(t0.elapsed().as_nanos() as u64, Ordering::Relaxed);
                        Ok(row)
                    })
                    .collect::<Result<Vec<_>, Failure>>()
            })
            .collect::<Result<_, _>>()?;
        progress.finish();
        let mut rows: Vec<Vec<SampleResult>> = vec![Vec::new(); self.variants.len()];
        for sample in per_sample {
            for (v, row) in sample.into_iter().enumerate() {
                rows[v].push(row);
            }
        }
        let timing = Timing {
            runs,
            wall: started.elapsed().as_secs_f64(),
            sim: sim_ns.into_inner() as f64 * 1e-9,
            worker: total_ns.into_inner() as f64 * 1e-9,
        };
        Ok((rows, timing))
    }
}

/// Where the time went (printed on stderr, never written: outputs stay deterministic).
struct Timing {
    runs: u64,
    /// Wall time of the parallel sample loop (s).
    wall: f64,
    /// Σ time inside the simulation (world construction and executor) (s).
    sim: f64,
    /// Σ time of the sample runs including draws and results (s).
    worker: f64,
}

impl Timing {
    fn report(&self, serial: f64) {
        if progress_mode().quiet {
            return;
        }
        let total = self.worker + serial;
        eprintln!(
            "{} sample-runs in {:.2} s ({:.1} per second); outside the simulation (draws, checks, results, files): {:.2} % of {:.2} s of work",
            self.runs,
            self.wall,
            self.runs as f64 / self.wall.max(1e-9),
            100.0 * (total - self.sim) / total.max(1e-12),
            total
        );
    }
}

/// Progress on stderr: done/total, ETA and the running rate within the bound, as a bar on
/// a terminal, otherwise as a plain line every `--progress-every` seconds; nothing with
/// `--quiet`.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    every: Option<std::time::Duration>,
    total: u64,
    start: Instant,
    last_line: std::sync::Mutex<Instant>,
    within: AtomicU64,
    done: AtomicU64,
}

impl Progress {
    fn new(total: u64) -> Self {
        use std::io::IsTerminal;
        let mode = progress_mode();
        let terminal = std::io::stderr().is_terminal();
        let bar = (terminal && !mode.quiet).then(|| {
            let bar = indicatif::ProgressBar::new(total);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "montecarlo [{bar:30}] {pos}/{len} sample-runs, within bound {msg}, eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            bar
        });
        let now = Instant::now();
        Self {
            bar,
            every: (!terminal && !mode.quiet)
                .then(|| std::time::Duration::from_secs_f64(mode.every)),
            total,
            start: now,
            last_line: std::sync::Mutex::new(now),
            within: AtomicU64::new(0),
            done: AtomicU64::new(0),
        }
    }

    fn add(&self, within: bool) {
        let w = self.within.fetch_add(u64::from(within), Ordering::Relaxed) + u64::from(within);
        let d = self.done.fetch_add(1, Ordering::Relaxed) + 1;
        let rate = format!("{:.1} %", 100.0 * w as f64 / d as f64);
        if let Some(bar) = &self.bar {
            bar.set_message(rate.clone());
            bar.inc(1);
        }
        if let Some(every) = self.every {
            let mut last = self.last_line.lock().unwrap_or_else(|e| e.into_inner());
            if last.elapsed() >= every && d < self.total {
                *last = Instant::now();
                let elapsed = self.start.elapsed().as_secs_f64();
                let eta = elapsed * (self.total - d) as f64 / d as f64;
                eprintln!(
                    "montecarlo: {d}/{} sample-runs, within bound {rate}, elapsed {elapsed:.0} s, eta {eta:.0} s",
                    self.total
                );
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// The default folder of a certificate of `name` (a scenario stem or name):
/// `montecarlo-<name>`, or `name` itself when it already starts with `montecarlo`.
pub(crate) fn folder_name(name: &str) -> String {
    if name.starts_with("montecarlo") {
        name.to_string()
    } else {
        format!("montecarlo-{name}")
    }
}

/// `skyform montecarlo merge DIR… --out DIR`.
fn merge(dirs: &[PathBuf], out: Option<PathBuf>, force: bool) -> Result<u8, Failure> {
    let (plan, rows) = files::read_shards(dirs)?;
    let out = default_out(out, &folder_name(&plan.name));
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let certificate = files::finalize(dir.path(), &plan, &rows)?;
    table::write(
        dir.path(),
        &table::markdown(&plan.name, plan.seed, &certificate),
    )?;
    let final_path = dir.commit()?;
    println!("{}", certificate.table());
    println!("results written to {}", final_path.display());
    Ok(0)
}
