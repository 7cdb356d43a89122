//! `skyform world` (ours): the shipped world scenes (`scenarios/world-*.toml`: a forest, a
//! street grid, crossing traffic; collisions on) flown under every planner rule (each
//! file's variants), and their table — crashes, closest agents, closest obstacle, delay —
//! optionally spliced into docs/results.md (block `<!-- skyform world: table -->`), so it
//! cannot go stale.

use super::paper::readme;
use super::{default_out, run_variant_with};
use crate::output::{write_json, AtomicDir};
use crate::report::significant;
use crate::Failure;
use anyhow::{anyhow, Context};
use rayon::prelude::*;
use serde::Serialize;
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;
use std::fmt::Write as _;
use std::path::PathBuf;

/// The scenes (embedded: the command works from any directory).
const FILES: &[(&str, &str)] = &[
    (
        "world-forest",
        include_str!("../../scenarios/world-forest.toml"),
    ),
    (
        "world-urban",
        include_str!("../../scenarios/world-urban.toml"),
    ),
    (
        "world-crossing-traffic",
        include_str!("../../scenarios/world-crossing-traffic.toml"),
    ),
];

/// One run (a scene under one rule) as the table counts it.
#[derive(Debug, Clone, Serialize)]
struct WorldRow {
    scene: &'static str,
    rule: String,
    /// "completed", "lost", "crashed" or "diverged".
    status: String,
    agents: usize,
    /// Agents crashed.
    crashed: usize,
    /// Agents closer to another than the safety distance.
    violations: usize,
    deadlocked: usize,
    captured: usize,
    /// Closest two flown agents (m), if any came within `metrics.pair_range`.
    min_separation: Option<f64>,
    /// Closest flown body centre to an obstacle surface (m; below r_b is a contact).
    min_clearance: Option<f64>,
    /// Mean over the agents of the final along-track delay (s).
    mean_delay: f64,
    /// When the first crash happened (s).
    first_crash: Option<f64>,
}

impl WorldRow {
    fn new(scene: &'static str, rule: String, s: &RunSummary) -> Self {
        let f: Vec<_> = s
            .agents
            .iter()
            .filter_map(|a| a.formation.as_ref())
            .collect();
        Self {
            scene,
            rule,
            status: s.status.to_string(),
            agents: s.agents.len(),
            crashed: s.crashes(),
            violations: s.separation_violations(),
            deadlocked: s.deadlocked(),
            captured: s.captured(),
            min_separation: f
                .iter()
                .filter_map(|x| x.min_agent_distance)
                .reduce(f64::min),
            min_clearance: f
                .iter()
                .flat_map(|x| x.min_obstacle_surface_distance.iter().copied())
                .filter(|d| d.is_finite())
                .reduce(f64::min),
            mean_delay: f.iter().map(|x| x.final_delay).sum::<f64>() / f.len().max(1) as f64,
            first_crash: s
                .collisions
                .as_ref()
                .and_then(|c| c.contacts.first())
                .filter(|_| s.crashes() > 0)
                .map(|c| c.t),
        }
    }

    fn line(&self) -> String {
        let g = |v: f64| significant(v, 3);
        let opt = |v: Option<f64>| v.map_or("—".into(), g);
        format!(
            "| {} | {} | {} | {} / {}{} | {} | {} | {} | {} | {} |",
            self.scene,
            self.rule,
            self.status,
            self.crashed,
            self.agents,
            self.first_crash
                .map_or(String::new(), |t| format!(" (first at {} s)", g(t))),
            self.violations,
            self.deadlocked + self.captured,
            opt(self.min_separation),
            opt(self.min_clearance),
            g(self.mean_delay),
        )
    }
}

fn table(rows: &[WorldRow]) -> String {
    let mut s = String::from(
        "| scene | rule | status | crashed agents | separation violations | deadlocked + \
         captured | min separation (m) | min clearance (m) | mean delay (s) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(s, "{}", r.line());
    }
    s
}

/// Flies every variant of every scene, in parallel; rows in file and variant order.
fn fly() -> Result<Vec<WorldRow>, Failure> {
    let mut jobs = Vec::new();
    for (stem, text) in FILES {
        let s = Scenario::from_toml(text)
            .map_err(|e| anyhow!("shipped scenario {stem}.toml is invalid: {e}"))?;
        for v in s.variants {
            jobs.push((*stem, v.name, v.file));
        }
    }
    jobs.par_iter()
        .map(|(stem, name, file)| {
            let s = run_variant_with(file, None, &format!("{stem}/{name}"), None, false)?;
            Ok(WorldRow::new(stem, name.clone(), &s))
        })
        .collect()
}

/// Flies the scenes, writes `table.md` and `world.json` into `out` (default `./out/world`),
/// prints the table, and splices it into `--readme` (which must mark block `table`).
pub fn world(
    out: Option<PathBuf>,
    force: bool,
    readme_file: Option<PathBuf>,
) -> Result<u8, Failure> {
    let out = default_out(out, "world");
    let text = match &readme_file {
        None => None,
        Some(p) => {
            let t = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read --readme {}", p.display()))
                .map_err(Failure::input)?;
            readme::splice_tagged(&t, "world", &[("table", String::new())])
                .with_context(|| format!("--readme {}", p.display()))
                .map_err(Failure::input)?;
            Some(t)
        }
    };
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let rows = fly()?;
    let t = table(&rows);
    std::fs::write(dir.path().join("table.md"), &t).context("cannot write table.md")?;
    write_json(&dir.path().join("world.json"), &rows)?;
    dir.commit()?;
    print!("{t}");
    if let (Some(path), Some(text)) = (readme_file, text) {
        let new = readme::splice_tagged(&text, "world", &[("table", t)]).map_err(Failure::input)?;
        std::fs::write(&path, new).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(0)
}
