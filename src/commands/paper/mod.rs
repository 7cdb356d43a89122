//! `skyform paper`: the paper's three experiments, its figures 4–13, and a report that
//! checks every claim against a measured number (plus skyform's §4.3 detour setup and its
//! Fig. 9b where the robust setup fails a claim).

mod claims;
pub(crate) mod figures;
pub mod readme;
mod sensitivity;
mod tables;

use super::{default_out, run_into};
use crate::output::{write_json, AtomicDir};
use crate::Failure;
use anyhow::{anyhow, Context};
use rayon::prelude::*;
use skyform::metrics::RunSummary;
use skyform::scenario::{Scenario, Variant};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The shipped scenarios the command runs (embedded: it works from any directory).
/// (run id, scenario file name, its text, boolean overrides).
type RunSpec = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(&'static str, bool)],
);

/// A run as used: id, file, overrides.
pub(crate) type Used = (String, String, Vec<(String, toml::Value)>);

const RUNS: &[RunSpec] = &[
    (
        "4.1-ptsmc",
        "paper-4.1-ptsmc.toml",
        include_str!("../../../scenarios/paper-4.1-ptsmc.toml"),
        &[],
    ),
    (
        "4.1-ptsmc-faithful",
        "paper-4.1-ptsmc-faithful.toml",
        include_str!("../../../scenarios/paper-4.1-ptsmc-faithful.toml"),
        &[],
    ),
    (
        "4.1-ftsmc",
        "paper-4.1-ftsmc.toml",
        include_str!("../../../scenarios/paper-4.1-ftsmc.toml"),
        &[],
    ),
    (
        "4.1-ftsmc-faithful",
        "paper-4.1-ftsmc.toml",
        include_str!("../../../scenarios/paper-4.1-ftsmc.toml"),
        &[("controller.guard.uz_floor", false)],
    ),
    (
        "4.2",
        "paper-4.2.toml",
        include_str!("../../../scenarios/paper-4.2.toml"),
        &[],
    ),
    (
        "4.2-faithful",
        "paper-4.2.toml",
        include_str!("../../../scenarios/paper-4.2.toml"),
        &[("controller.guard.uz_floor", false)],
    ),
    (
        "4.3",
        "paper-4.3.toml",
        include_str!("../../../scenarios/paper-4.3.toml"),
        &[],
    ),
    (
        "4.3-faithful",
        "paper-4.3-faithful.toml",
        include_str!("../../../scenarios/paper-4.3-faithful.toml"),
        &[],
    ),
    (
        "4.3-detour",
        "paper-4.3-detour.toml",
        include_str!("../../../scenarios/paper-4.3-detour.toml"),
        &[],
    ),
];

pub(crate) struct RunResult {
    pub(crate) summary: RunSummary,
    /// summary.json relative to the output directory
    pub(crate) source: String,
    /// m g of the vehicle (N).
    pub(crate) hover_thrust: f64,
}

/// One simulation of the paper's: a variant of a shipped scenario, with what it is called.
struct Job {
    /// Key in the result map ("4.2/rbf-ptsmc", "omega-30|4.1-ptsmc").
    id: String,
    /// Its folder relative to the output directory.
    rel: String,
    /// Scenario name for summary.json.
    scenario: String,
    variant: Variant,
}

impl Job {
    fn run(&self, out: &Path) -> Result<RunResult, Failure> {
        let v = &self.variant;
        // the figures are drawn afterwards from the files this writes
        let summary = run_into(&out.join(&self.rel), &self.scenario, v, &self.id, None)?;
        Ok(RunResult {
            summary,
            source: format!("{}/summary.json", self.rel),
            hover_thrust: v.file.vehicle.mass * v.file.vehicle.gravity,
        })
    }
}

/// The runs of the paper (`RUNS`) and, for each alternative of `sensitivity`, the robust and
/// beyond runs with that alternative applied (where it applies).
fn jobs() -> Result<(Vec<Job>, Vec<Used>), Failure> {
    let mut jobs = Vec::new();
    let mut used = Vec::new();
    for (key, file, text, overrides) in RUNS {
        let ov: Vec<(String, toml::Value)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), toml::Value::Boolean(*v)))
            .collect();
        let scenario = Scenario::from_toml_with(text, &ov)
            .map_err(|e| anyhow!("shipped scenario {file} is invalid: {e}"))?;
        used.push((key.to_string(), file.to_string(), ov));
        let name = if scenario.name.is_empty() {
            key.to_string()
        } else {
            scenario.name.clone()
        };
        let sub = |v: &Variant| {
            if scenario.has_variants {
                format!("{key}/{}", v.name)
            } else {
                key.to_string()
            }
        };
        for v in &scenario.variants {
            jobs.push(Job {
                id: sub(v),
                rel: format!("runs/{}", sub(v)),
                scenario: name.clone(),
                variant: v.clone(),
            });
            if !sensitivity::RUNS.contains(key) {
                continue;
            }
            for a in sensitivity::ALTERNATIVES {
                let mut alt = v.clone();
                if (a.apply)(&mut alt.file) {
                    jobs.push(Job {
                        id: format!("{}|{}", a.id, sub(v)),
                        rel: format!("runs/sensitivity/{}/{}", a.id, sub(v)),
                        scenario: name.clone(),
                        variant: alt,
                    });
                }
            }
        }
    }
    jobs.extend(tables::jobs()?);
    Ok((jobs, used))
}

/// Runs everything into `out` (default `./out/paper`), the independent runs in parallel.
/// Exits 0 even though the faithful runs diverge: their divergence is a measured result,
/// reported in report.md.
pub fn paper(out: Option<PathBuf>, force: bool, readme: Option<&Path>) -> Result<u8, Failure> {
    let out = default_out(out, "paper");
    let readme_text = match readme {
        Some(p) => Some(
            std::fs::read_to_string(p)
                .with_context(|| format!("cannot read --readme {}", p.display()))
                .map_err(Failure::input)?,
        ),
        None => None,
    };
    let (jobs, used) = jobs()?;
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let done: Vec<(String, RunResult)> = jobs
        .par_iter()
        .map(|j| Ok((j.id.clone(), j.run(dir.path())?)))
        .collect::<Result<_, Failure>>()?;
    let results: BTreeMap<String, RunResult> = done.into_iter().collect();
    let get_in = |prefix: &str, k: &str| {
        results
            .get(&format!("{prefix}{k}"))
            .or_else(|| results.get(k))
            .ok_or_else(|| Failure::from(anyhow!("run {k} missing")))
    };
    figures::figures(dir.path(), dir.path()).map_err(Failure::from)?;
    let replays = results.iter().filter(|(k, _)| k.starts_with("4.3"));
    super::view::write_all(
        dir.path(),
        replays.map(|(_, r)| r.source.replace("/summary.json", "")),
    )?;
    let montecarlo = super::montecarlo::certificate::certificate(dir.path())?;
    let mut claims = claims::claims(&|k| get_in("", k))?;
    let alternatives = sensitivity::ALTERNATIVES
        .iter()
        .map(|a| {
            let prefix = format!("{}|", a.id);
            claims::claims(&|k| get_in(&prefix, k))
        })
        .collect::<Result<Vec<_>, Failure>>()?;
    claims::add_sensitivity(&mut claims, &alternatives);
    write_json(&dir.path().join("claims.json"), &claims)?;
    let base_runs: BTreeMap<String, &RunResult> = results
        .iter()
        .filter(|(k, _)| !k.contains('|'))
        .filter(|(k, _)| !k.starts_with("table"))
        .map(|(k, r)| (k.clone(), r))
        .collect();
    let report = claims::report_md(&claims, &base_runs, &used);
    std::fs::write(dir.path().join("report.md"), &report).context("cannot write report.md")?;
    let mut blocks = vec![
        ("claims", claims::claims_table(&claims)),
        ("sensitivity", claims::sensitivity_table(&claims)),
        ("montecarlo-4.1", montecarlo),
    ];
    blocks.extend(tables::tables(&results)?);
    std::fs::write(dir.path().join("readme.md"), readme::render(&blocks))
        .context("cannot write readme.md")?;
    let final_path = dir.commit()?;
    if let (Some(p), Some(text)) = (readme, readme_text) {
        let new = readme::splice(&text, &blocks).map_err(Failure::input)?;
        std::fs::write(p, new).with_context(|| format!("cannot write {}", p.display()))?;
        println!("generated tables of {} rewritten", p.display());
    }
    println!("{}", claims::claims_table(&claims));
    println!(
        "figures, runs and report.md written to {}",
        final_path.display()
    );
    Ok(0)
}
