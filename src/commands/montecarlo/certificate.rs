//! The §4.1 certificate of `skyform paper`: `scenarios/montecarlo-4.1.toml` (1 000 starts,
//! e0 log-uniform in [0.01, 20] m, PTSMC robust / PTSMC faithful / FTSMC on the same
//! draws) into `<paper>/montecarlo-4.1/`, and its table for docs/results.md.

use super::files::{finalize, Certificate};
use super::Plan;
use crate::Failure;
use anyhow::{anyhow, Context};
use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

const FILE: &str = "montecarlo-4.1.toml";
const TEXT: &str = include_str!("../../../scenarios/montecarlo-4.1.toml");

/// Folder of the certificate inside the paper's output directory.
pub(crate) const DIR: &str = "montecarlo-4.1";

/// Runs the certificate into `<out>/montecarlo-4.1/`; returns the docs/results.md block.
pub(crate) fn certificate(out: &Path) -> Result<String, Failure> {
    let started = Instant::now();
    let path = Path::new(FILE);
    let plan = Plan::new(
        path,
        "montecarlo-4.1",
        TEXT.to_string(),
        Vec::new(),
        None,
        None,
    )
    .map_err(|f| Failure::from(anyhow!("shipped scenario {FILE} is invalid: {:#}", f.error)))?;
    let dir = out.join(DIR);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let (rows, timing) = plan.fly(0, 1)?;
    let cert = finalize(&dir, &plan, &rows)?;
    timing.report(started.elapsed().as_secs_f64() - timing.wall);
    Ok(table(&cert, plan.samples, plan.seed))
}

fn pct(x: f64) -> String {
    format!("{:.1}", 100.0 * x)
}

fn m(x: f64) -> String {
    format!("{x:.3}")
}

/// Rate per e0 bin with its interval, one column per variant, then the summary rows.
fn table(c: &Certificate, samples: u64, seed: u64) -> String {
    let mut s = String::new();
    let names: Vec<&str> = c.variants.iter().map(|(n, _)| n.as_str()).collect();
    let _ = writeln!(
        s,
        "| e0 bin (m) | n | {} |",
        names
            .iter()
            .map(|n| format!("{n}: within bound, % [Wilson 95 %]"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(names.len()));
    let bins = c.variants.first().map_or(&[][..], |(_, t)| &t.bins[..]);
    for (k, b) in bins.iter().enumerate() {
        let cells: Vec<String> = c
            .variants
            .iter()
            .map(|(_, t)| {
                let b = &t.bins[k];
                match (b.rate, b.wilson95) {
                    (Some(r), Some(w)) => format!("{} [{}, {}]", pct(r), pct(w[0]), pct(w[1])),
                    _ => "—".to_string(),
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "| {}–{} | {} | {} |",
            m(b.e0_min),
            m(b.e0_max),
            b.n,
            cells.join(" | ")
        );
    }
    let row = |label: &str, f: &dyn Fn(&skyform::montecarlo::Tally) -> String| {
        let cells: Vec<String> = c.variants.iter().map(|(_, t)| f(t)).collect();
        format!("| {label} | | {} |\n", cells.join(" | "))
    };
    s.push_str(&row(&format!("all ({samples} samples)"), &|t| {
        format!(
            "**{}** [{}, {}]",
            pct(t.rate),
            pct(t.wilson95[0]),
            pct(t.wilson95[1])
        )
    }));
    s.push_str(&row("lost", &|t| t.lost.to_string()));
    s.push_str(&row("crashed", &|t| t.crashed.to_string()));
    s.push_str(&row("diverged", &|t| t.diverged.to_string()));
    s.push_str(&row("bound (s)", &|t| format!("{}", t.bound)));
    s.push_str(&row("largest e0 bin with ≥ 99 %", &|t| {
        t.largest_bin_rate99
            .map_or("none".to_string(), |[a, b]| format!("{}–{} m", m(a), m(b)))
    }));
    s.push_str(&row("≥ 99 % in every bin up to e0 =", &|t| {
        t.rate99_up_to_e0
            .map_or("— (first bin below 99 %)".to_string(), |e| {
                format!("{} m", m(e))
            })
    }));
    let _ = writeln!(
        s,
        "\nMeasured by `skyform paper` (`scenarios/{FILE}`, seed {seed}; files in `out/paper/{DIR}/`)."
    );
    s
}
