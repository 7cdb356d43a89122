//! `skyform encounters`: the shipped encounter benchmark (docs/encounters.md) — every
//! variant of every `scenarios/encounter-*.toml` flown under each planner rule — and its
//! per-rule table, optionally spliced into docs/results.md and
//! docs/encounters.md (blocks `<!-- skyform encounters: NAME -->`), so they cannot go stale.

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

/// The benchmark's files (embedded: the command works from any directory).
const FILES: &[(&str, &str)] = &[
    (
        "encounter-circle",
        include_str!("../../scenarios/encounter-circle.toml"),
    ),
    (
        "encounter-cross-90",
        include_str!("../../scenarios/encounter-cross-90.toml"),
    ),
    (
        "encounter-crossing",
        include_str!("../../scenarios/encounter-crossing.toml"),
    ),
    (
        "encounter-obstacles",
        include_str!("../../scenarios/encounter-obstacles.toml"),
    ),
    (
        "encounter-offset",
        include_str!("../../scenarios/encounter-offset.toml"),
    ),
    (
        "encounter-overtake",
        include_str!("../../scenarios/encounter-overtake.toml"),
    ),
    (
        "encounter-sphere",
        include_str!("../../scenarios/encounter-sphere.toml"),
    ),
    (
        "encounter-swap-2",
        include_str!("../../scenarios/encounter-swap-2.toml"),
    ),
];

/// A row of the table: its label and the scenario fields it sets (TOML values).
type Row = (&'static str, &'static [(&'static str, &'static str)]);

const RULE: &str = "planner.virtual_force.rule";

/// The rules and the baseline (docs/results.md, docs/encounters.md: blocks `table` and
/// `failures`).
const RULES: &[Row] = &[
    ("paper", &[(RULE, "\"paper\"")]),
    ("head-on", &[(RULE, "\"head-on\"")]),
    ("detour", &[(RULE, "\"detour\"")]),
    ("cbf (Wang et al. 2017)", &[(RULE, "\"cbf\"")]),
    ("keep-right (default)", &[]),
];

/// Ingredients, one change from a rule each (docs: block `ingredients`, `--ingredients`).
const INGREDIENTS: &[Row] = &[
    (
        "detour + limit 5 m",
        &[(RULE, "\"detour\""), ("planner.attraction_limit", "5.0")],
    ),
    (
        "keep-right, gate always",
        &[
            (RULE, "\"keep-right\""),
            ("planner.virtual_force.gate", "\"always\""),
        ],
    ),
    (
        "keep-right, obstacle slide as detour",
        &[
            (RULE, "\"keep-right\""),
            ("planner.virtual_force.obstacle", "\"detour\""),
        ],
    ),
    (
        "keep-right + limit 5 m",
        &[
            (RULE, "\"keep-right\""),
            ("planner.attraction_limit", "5.0"),
        ],
    ),
];

/// The link grades of docs/scenarios.md (`--links`: block `links`), each flown under every
/// rule of [`RULES`]: the planners hear each other only through these messages.
const LINKS: &[Row] = &[
    (
        "mocap-grade",
        &[
            ("communication.rate", "100.0"),
            ("communication.latency", "0.01"),
        ],
    ),
    (
        "radio-grade",
        &[
            ("communication.rate", "10.0"),
            ("communication.latency", "0.1"),
            ("communication.jitter", "0.02"),
            ("communication.loss", "0.2"),
            ("communication.range", "30.0"),
        ],
    ),
    (
        "poor",
        &[
            ("communication.rate", "5.0"),
            ("communication.latency", "0.3"),
            (
                "communication.loss",
                "{ kind = \"gilbert-elliott\", good_to_bad = 0.1333, bad_to_good = 0.2 }",
            ),
        ],
    ),
];

/// Every rule under every link grade: "rule, link" and both rows' fields.
fn under_links() -> Vec<(String, Vec<(&'static str, &'static str)>)> {
    let mut rows = Vec::new();
    for (rule, sets) in RULES {
        for (link, link_sets) in LINKS {
            let all = sets.iter().chain(link_sets.iter()).copied().collect();
            rows.push((format!("{rule}, {link}"), all));
        }
    }
    rows
}

/// Rows with owned labels.
fn owned(rows: &[Row]) -> Vec<(String, Vec<(&'static str, &'static str)>)> {
    rows.iter()
        .map(|(l, sets)| (l.to_string(), sets.to_vec()))
        .collect()
}

/// One run's outcome as the table counts it.
#[derive(Debug, Clone, Serialize)]
struct RunRow {
    /// `file/variant`.
    case: String,
    /// "completed", "lost", "crashed" or "diverged".
    status: String,
    deadlocked: usize,
    captured: usize,
    violations: usize,
    /// Agents crashed (`[collisions]` `on_contact = "crash"`; 0 without).
    crashed: usize,
    /// Closest two agents (m), if any came within `metrics.pair_range`.
    min_separation: Option<f64>,
    /// Every agent's delay in every encounter (s).
    delays: Vec<f64>,
    /// Flown path over reference path, minus 1, summed over the agents.
    path_overhead: f64,
}

impl RunRow {
    fn new(case: String, s: &RunSummary) -> Self {
        let f: Vec<_> = s
            .agents
            .iter()
            .filter_map(|a| a.formation.as_ref())
            .collect();
        let path: f64 = f.iter().map(|x| x.path_length).sum();
        let reference: f64 = f.iter().map(|x| x.reference_length).sum();
        Self {
            case,
            status: s.status.to_string(),
            deadlocked: s.deadlocked(),
            captured: s.captured(),
            violations: s.separation_violations(),
            crashed: s.crashes(),
            min_separation: f
                .iter()
                .filter_map(|x| x.min_agent_distance)
                .reduce(f64::min),
            delays: s.encounters.iter().flat_map(|e| e.delay).collect(),
            path_overhead: path / reference - 1.0,
        }
    }
    /// Ran to the end (a lost run is judged by its deadlocks and captures).
    fn completed(&self) -> bool {
        self.status != "diverged"
    }
    /// What failed, if anything ("diverged", "deadlock", "capture", "violation", "crash").
    fn failures(&self) -> Vec<&'static str> {
        if !self.completed() {
            return vec!["diverged"];
        }
        [
            (self.deadlocked > 0, "deadlock"),
            (self.captured > 0, "capture"),
            (self.violations > 0, "violation"),
            (self.crashed > 0, "crash"),
        ]
        .into_iter()
        .filter_map(|(on, w)| on.then_some(w))
        .collect()
    }
}

/// A rule's line of the table.
#[derive(Debug, Clone, Serialize)]
struct RuleRow {
    rule: String,
    sets: Vec<String>,
    runs: Vec<RunRow>,
}

impl RuleRow {
    /// | rule | runs | deadlock runs | capture runs | violation runs | crash runs | min separation |
    /// mean delay | max delay | path overhead | — a diverged run counts as a deadlock run
    /// and adds nothing else.
    fn line(&self) -> String {
        let done: Vec<&RunRow> = self.runs.iter().filter(|r| r.completed()).collect();
        let count = |f: &dyn Fn(&RunRow) -> bool| done.iter().filter(|r| f(r)).count();
        let dead = self.runs.len() - done.len() + count(&|r| r.deadlocked > 0);
        let delays: Vec<f64> = done.iter().flat_map(|r| r.delays.iter().copied()).collect();
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let over: Vec<f64> = done.iter().map(|r| r.path_overhead).collect();
        let g = |v: f64| significant(v, 3);
        format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            self.rule,
            self.runs.len(),
            dead,
            count(&|r| r.captured > 0),
            count(&|r| r.violations > 0),
            count(&|r| r.crashed > 0),
            done.iter()
                .filter_map(|r| r.min_separation)
                .reduce(f64::min)
                .map_or("—".into(), g),
            g(mean(&delays)),
            g(delays.iter().copied().fold(0.0, f64::max)),
            g(100.0 * mean(&over)),
        )
    }
    fn failures(&self) -> String {
        let f: Vec<String> = self
            .runs
            .iter()
            .filter(|r| !r.failures().is_empty())
            .map(|r| format!("{} ({})", r.case, r.failures().join(", ")))
            .collect();
        if f.is_empty() {
            format!("- `{}`: none\n", self.rule)
        } else {
            format!("- `{}`: {}\n", self.rule, f.join("; "))
        }
    }
}

fn table(rows: &[RuleRow]) -> String {
    let mut s = String::from(
        "| rule | runs | deadlock runs | capture runs | violation runs | crash runs \
         | min separation (m) | mean delay per encounter (s) | max delay (s) \
         | path overhead (%) |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        let _ = writeln!(s, "{}", r.line());
    }
    s
}

/// Flies the benchmark under every row, in parallel; results in the rows' order.
fn fly(rows: &[(String, Vec<(&'static str, &'static str)>)]) -> Result<Vec<RuleRow>, Failure> {
    let mut jobs = Vec::new();
    for (r, (_, sets)) in rows.iter().enumerate() {
        let ov: Vec<(String, toml::Value)> = sets
            .iter()
            .map(|(k, v)| Ok((k.to_string(), super::parse_value(k, v)?)))
            .collect::<Result<_, Failure>>()?;
        for (stem, text) in FILES {
            let s = Scenario::from_toml_with(text, &ov)
                .map_err(|e| anyhow!("shipped scenario {stem}.toml is invalid: {e}"))?;
            for v in s.variants {
                let case = if s.has_variants {
                    format!("{stem}/{}", v.name)
                } else {
                    stem.to_string()
                };
                jobs.push((r, case, v.file));
            }
        }
    }
    let done: Vec<(usize, RunRow)> = jobs
        .par_iter()
        .map(|(r, case, file)| {
            let label = format!("{} {case}", rows[*r].0);
            let s = run_variant_with(file, None, &label, None, false)?;
            Ok((*r, RunRow::new(case.clone(), &s)))
        })
        .collect::<Result<_, Failure>>()?;
    let mut out: Vec<RuleRow> = rows
        .iter()
        .map(|(rule, sets)| RuleRow {
            rule: rule.clone(),
            sets: sets.iter().map(|(k, v)| format!("{k}={v}")).collect(),
            runs: Vec::new(),
        })
        .collect();
    for (r, run) in done {
        out[r].runs.push(run);
    }
    Ok(out)
}

/// Runs the benchmark (with keep-right's ingredients if asked), writes `table.md` and
/// `encounters.json` into `out` (default `./out/encounters`), prints the tables, and
/// splices the blocks it computed into each `--readme` file (every file must mark at
/// least one block).
pub fn encounters(
    out: Option<PathBuf>,
    force: bool,
    readmes: &[PathBuf],
    ingredients: bool,
    links: bool,
) -> Result<u8, Failure> {
    let out = default_out(out, "encounters");
    let texts: Vec<(PathBuf, String)> = readmes
        .iter()
        .map(|p| {
            std::fs::read_to_string(p)
                .with_context(|| format!("cannot read --readme {}", p.display()))
                .map(|t| (p.clone(), t))
                .map_err(Failure::input)
        })
        .collect::<Result<_, Failure>>()?;
    let names = [
        "table",
        "failures",
        "ingredients",
        "links",
        "links-failures",
    ];
    for (path, text) in &texts {
        if !names
            .iter()
            .any(|n| text.contains(&readme::open_tagged("encounters", n)))
        {
            return Err(Failure::input(anyhow!(
                "--readme {}: no `{}` block (NAME: {})",
                path.display(),
                readme::open_tagged("encounters", "NAME"),
                names.join(", ")
            )));
        }
    }
    for (path, text) in &texts {
        // a marker without its closing one is found before anything is flown or written
        let probe: Vec<(&str, String)> = names
            .iter()
            .filter(|n| text.contains(&readme::open_tagged("encounters", n)))
            .map(|n| (*n, String::new()))
            .collect();
        readme::splice_tagged(text, "encounters", &probe)
            .with_context(|| format!("--readme {}", path.display()))
            .map_err(Failure::input)?;
    }
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let rules = fly(&owned(RULES))?;
    let extra = if ingredients {
        fly(&owned(INGREDIENTS))?
    } else {
        Vec::new()
    };
    let linked = if links {
        fly(&under_links())?
    } else {
        Vec::new()
    };
    let t = table(&rules);
    let failures: String = rules.iter().map(RuleRow::failures).collect();
    let mut md = format!("{t}\n{failures}");
    let mut blocks = vec![("table", t), ("failures", failures)];
    if ingredients {
        let t = table(&extra);
        let _ = write!(md, "\n{t}");
        blocks.push(("ingredients", t));
    }
    if links {
        let t = table(&linked);
        let f: String = linked.iter().map(RuleRow::failures).collect();
        let _ = write!(md, "\n{t}\n{f}");
        blocks.push(("links", t));
        blocks.push(("links-failures", f));
    }
    std::fs::write(dir.path().join("table.md"), &md).context("cannot write table.md")?;
    let all: Vec<&RuleRow> = rules.iter().chain(&extra).chain(&linked).collect();
    write_json(&dir.path().join("encounters.json"), &all)?;
    dir.commit()?;
    print!("{md}");
    for (path, text) in texts {
        let marked: Vec<(&str, String)> = blocks
            .iter()
            .filter(|(name, _)| text.contains(&readme::open_tagged("encounters", name)))
            .cloned()
            .collect();
        let new = readme::splice_tagged(&text, "encounters", &marked).map_err(Failure::input)?;
        std::fs::write(&path, new).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(0)
}
