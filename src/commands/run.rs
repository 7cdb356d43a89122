//! `skyform run`: every variant of a scenario, with CSV, JSON and a printed table.

use super::{default_out, load, parse_assignment, parse_value, run_into, stem};
use crate::output::{write_json, AtomicDir};
use crate::report;
use crate::{exit, Failure};
use std::path::{Path, PathBuf};

/// What the user confirmed on the command line.
#[derive(Debug, Clone, Copy, Default)]
pub struct Confirm {
    /// Warnings are errors (`--strict`).
    pub strict: bool,
    /// Run even if the output does not fit on the disk (`--yes`).
    pub yes: bool,
}

/// Runs the scenario at `path`; returns the exit code (3 if any variant diverged).
pub fn run(
    path: &Path,
    out: Option<PathBuf>,
    force: bool,
    set: &[String],
    replay: bool,
    confirm: Confirm,
) -> Result<u8, Failure> {
    let mut overrides = Vec::new();
    for s in set {
        let (k, v) = parse_assignment(s)?;
        let value = parse_value(&k, &v)?;
        overrides.push((k, value));
    }
    let scenario = load(path, &overrides)?;
    if confirm.strict && !scenario.warnings.is_empty() {
        return Err(Failure::input(anyhow::anyhow!(
            "--strict: {} warning{} above; nothing was run",
            scenario.warnings.len(),
            if scenario.warnings.len() == 1 {
                ""
            } else {
                "s"
            }
        )));
    }
    let out = default_out(out, &stem(path));
    super::cost::check(&scenario.variants, &out, confirm.yes)?;
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let name = if scenario.name.is_empty() {
        stem(path)
    } else {
        scenario.name.clone()
    };
    if replay {
        for v in &scenario.variants {
            super::view::check_replayable(v)?;
        }
    }
    let mut results = Vec::new();
    for v in &scenario.variants {
        let vdir = if scenario.has_variants {
            dir.path().join(&v.name)
        } else {
            dir.path().to_path_buf()
        };
        let summary = run_into(&vdir, &name, v, &v.name, None)?;
        if replay {
            super::view::write(&vdir, None)?;
        }
        results.push((v.name.clone(), summary));
    }
    if scenario.has_variants {
        write_json(
            &dir.path().join("comparison.json"),
            &report::comparison(&name, &results),
        )?;
    }
    let final_path = dir.commit()?;
    println!("{}", report::table(&name, &results));
    let ptsmc: Vec<bool> = scenario
        .variants
        .iter()
        .map(|v| {
            let c = &v.file.controller;
            matches!(c.position, skyform::control::PositionLaw::Ptsmc(_))
                && matches!(c.attitude, skyform::control::AttitudeLaw::Ptsmc(_))
        })
        .collect();
    if let Some(hint) = report::limit_cycle_hint(&results, &ptsmc) {
        println!("{hint}");
    }
    println!("results written to {}", final_path.display());
    Ok(if results.iter().any(|(_, s)| s.divergence.is_some()) {
        exit::DIVERGED
    } else {
        0
    })
}
