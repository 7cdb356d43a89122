//! `table.md`: a certificate's outcome and one-yardstick table in Markdown, one row per
//! variant, as docs quote it; `--readme FILE` writes the same table into FILE's block
//! between `<!-- skyform montecarlo: NAME -->` and `<!-- /skyform montecarlo: NAME -->`
//! (NAME the scenario's `name`), so a page's table is the program's output, not a copy.

use super::files::Certificate;
use crate::commands::paper::readme::{open_tagged, splice_tagged};
use crate::report::sig3;
use crate::Failure;
use anyhow::{anyhow, Context};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The marker tag of the blocks.
const TAG: &str = "montecarlo";

fn pct(n: u64, of: u64) -> String {
    format!("{:.1} %", 100.0 * n as f64 / of.max(1) as f64)
}

fn metres(x: Option<f64>) -> String {
    x.map_or("diverged".to_string(), sig3)
}

/// The table of `certificate` for scenario `name` drawn with `seed`.
pub(crate) fn markdown(name: &str, seed: u64, certificate: &Certificate) -> String {
    let Some((_, first)) = certificate.variants.first() else {
        return String::new();
    };
    let y = first.yardstick.yardstick;
    let (tol, time) = (sig3(y.tolerance), sig3(y.time));
    let crashed = certificate.variants.iter().any(|(_, t)| t.crashed > 0);
    let mut s = format!(
        "`skyform montecarlo` of `{name}`, seed {seed}, {} samples per variant on the same \
         draws. Settled: every axis within {tol} m from {time} s on, neither lost nor \
         diverged; error: each sample's 95th-percentile ‖P − ξ_d‖ after {time} s (worst \
         agent), its median and 95th percentile over the samples (\"diverged\" when more \
         than 5 % diverge).\n\n",
        first.samples
    );
    let crash_head = if crashed { " crashed |" } else { "" };
    let _ = writeln!(
        s,
        "| controller | completed | lost |{crash_head} diverged | own bound (s) | within own bound | settled to {tol} m by {time} s [Wilson 95 %] | p95 error: median (m) | 95th percentile over samples (m) |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|{}---|---|---|---|---|---|",
        if crashed { "---|" } else { "" }
    );
    for (variant, t) in &certificate.variants {
        let n = t.samples;
        let crash = if crashed {
            format!(" {} |", pct(t.crashed, n))
        } else {
            String::new()
        };
        let ys = &t.yardstick;
        let _ = writeln!(
            s,
            "| {variant} | {} | {} |{crash} {} | {} | {} | {} [{:.1}, {:.1}] | {} | {} |",
            pct(t.completed, n),
            pct(t.lost, n),
            pct(t.diverged, n),
            sig3(t.bound),
            pct(t.within_bound, n),
            pct(ys.settled, n),
            100.0 * ys.wilson95[0],
            100.0 * ys.wilson95[1],
            metres(ys.error_p95_median),
            metres(ys.error_p95_p95),
        );
    }
    s
}

/// The `--readme` files read before flying: every one must hold scenario `name`'s block,
/// so that a missing marker is an input error and nothing is flown or written.
pub(crate) fn read_targets(
    files: &[PathBuf],
    name: &str,
) -> Result<Vec<(PathBuf, String)>, Failure> {
    files
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read --readme {}", p.display()))
                .map_err(Failure::input)?;
            let marker = open_tagged(TAG, name);
            if !text.contains(&marker) {
                return Err(Failure::input(anyhow!(
                    "--readme {} has no `{marker}` block for scenario `{name}`; add the \
                     marker and its closing `<!-- /skyform {TAG}: {name} -->` where the \
                     table goes",
                    p.display()
                )));
            }
            Ok((p.clone(), text))
        })
        .collect()
}

/// Writes `table` into scenario `name`'s block of each target.
pub(crate) fn splice_into(
    targets: &[(PathBuf, String)],
    name: &str,
    table: &str,
) -> Result<(), Failure> {
    for (path, text) in targets {
        let new = splice_tagged(text, TAG, &[(name, table.to_string())])
            .with_context(|| format!("--readme {}", path.display()))
            .map_err(Failure::input)?;
        std::fs::write(path, new)
            .with_context(|| format!("cannot write --readme {}", path.display()))?;
    }
    Ok(())
}

/// `table.md` in `dir`.
pub(crate) fn write(dir: &Path, table: &str) -> Result<(), Failure> {
    let path = dir.join("table.md");
    std::fs::write(&path, table).with_context(|| format!("cannot write {}", path.display()))?;
    Ok(())
}
