//! `skyform paper`: the paper's three experiments, its figures 4–13, and a report that
//! checks every claim against a measured number (plus skyform's §4.3 detour setup and its
//! Fig. 9b where the robust setup fails a claim).

mod claims;
mod figures;

use super::{default_out, run_into};
use crate::output::{write_json, AtomicDir};
use crate::Failure;
use anyhow::{anyhow, Context};
use skyform::math::Vec3;
use skyform::metrics::RunSummary;
use skyform::planner::apf::Obstacle;
use skyform::scenario::Scenario;
use skyform::sim::{Observer, SimError, StepView};
use std::collections::BTreeMap;
use std::path::PathBuf;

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

/// Per-agent signals kept in memory for the figures (at the output decimation).
#[derive(Default)]
pub(crate) struct Trace {
    pub(crate) every: u64,
    pub(crate) t: Vec<f64>,
    pub(crate) agents: Vec<AgentTrace>,
}

#[derive(Default, Clone)]
pub(crate) struct AgentTrace {
    pub(crate) e: Vec<Vec3>,
    pub(crate) att: Vec<Vec3>,
    pub(crate) thrust: Vec<f64>,
    pub(crate) tau: Vec<Vec3>,
    pub(crate) fz: Vec<f64>,
    pub(crate) fz_hat: Vec<f64>,
    pub(crate) p: Vec<Vec3>,
    pub(crate) xd: Vec<Vec3>,
}

impl Observer for Trace {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if !step.step.is_multiple_of(self.every) {
            return Ok(());
        }
        if self.agents.is_empty() {
            self.agents = vec![AgentTrace::default(); step.samples.len()];
        }
        self.t.push(step.t);
        for (a, s) in self.agents.iter_mut().zip(step.samples) {
            a.e.push(s.e);
            a.att.push(s.attitude_err);
            a.thrust.push(s.thrust);
            a.tau.push(s.tau);
            a.fz.push(s.disturbance.z);
            a.fz_hat.push(s.f_hat.z);
            a.p.push(s.kin.position);
            a.xd.push(s.desired.p);
        }
        Ok(())
    }
}

pub(crate) struct RunResult {
    pub(crate) summary: RunSummary,
    pub(crate) trace: Trace,
    /// The scenario's obstacles (for the 3-D figures).
    pub(crate) obstacles: Vec<Obstacle>,
    /// summary.json relative to the output directory
    pub(crate) source: String,
}

/// Runs everything into `out` (default `./out/paper`). Exits 0 even though the
/// faithful runs diverge: their divergence is a measured result, reported in report.md.
pub fn paper(out: Option<PathBuf>, force: bool) -> Result<u8, Failure> {
    let out = default_out(out, "paper");
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let mut results: BTreeMap<String, RunResult> = BTreeMap::new();
    let mut used = Vec::new();
    for (key, file, text, overrides) in RUNS {
        let ov: Vec<(String, toml::Value)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), toml::Value::Boolean(*v)))
            .collect();
        let scenario = Scenario::from_toml_with(text, &ov)
            .map_err(|e| anyhow!("shipped scenario {file} is invalid: {e}"))?;
        used.push((key.to_string(), file.to_string(), ov));
        for v in &scenario.variants {
            let rel = if scenario.has_variants {
                format!("runs/{key}/{}", v.name)
            } else {
                format!("runs/{key}")
            };
            let vdir = dir.path().join(&rel);
            let mut trace = Trace {
                every: v.file.simulation.output_every,
                ..Trace::default()
            };
            let label = format!("{key}/{}", v.name);
            let name = if scenario.name.is_empty() {
                key.to_string()
            } else {
                scenario.name.clone()
            };
            let summary = run_into(&vdir, &name, v, &label, Some(&mut trace))?;
            let id = if scenario.has_variants {
                format!("{key}/{}", v.name)
            } else {
                key.to_string()
            };
            results.insert(
                id,
                RunResult {
                    summary,
                    trace,
                    obstacles: v.file.obstacles.clone(),
                    source: format!("{rel}/summary.json"),
                },
            );
        }
    }
    let get = |k: &str| {
        results
            .get(k)
            .ok_or_else(|| Failure::from(anyhow!("run {k} missing")))
    };
    figures::figures(dir.path(), &results).map_err(Failure::from)?;
    let claims = claims::claims(&get)?;
    write_json(&dir.path().join("claims.json"), &claims)?;
    let report = claims::report_md(&claims, &results, &used);
    std::fs::write(dir.path().join("report.md"), &report).context("cannot write report.md")?;
    let final_path = dir.commit()?;
    println!("{}", claims::claims_table(&claims));
    println!(
        "figures, runs and report.md written to {}",
        final_path.display()
    );
    Ok(0)
}
