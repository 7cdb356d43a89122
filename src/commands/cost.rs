//! What a run will cost, said before it starts: agent-steps, output bytes and time at the
//! measured rate, printed above a threshold; a refusal when the disk cannot hold the
//! output (unless `--yes`).

use crate::Failure;
use anyhow::anyhow;
use skyform::scenario::output::OutputFormat;
use skyform::scenario::Variant;
use std::path::Path;

/// Agent-steps per second and thread of the full pipeline (docs/performance.md: 0.87 M,
/// scalar, the median of the 10⁴-agent swarm on one thread; the batched kernel is faster).
pub const RATE_PER_THREAD: f64 = 0.87e6;
/// Bytes per recorded value (ours, measured: ≈ 15 B per CSV column, shortest round-trip
/// numbers; Parquet with Snappy about half).
const CSV_BYTES: f64 = 16.0;
const PARQUET_BYTES: f64 = 8.0;
/// Above either the estimate is printed before the run: ≈ 20 min on one thread, or 1 GB.
pub const PRINT_AGENT_STEPS: f64 = 1e9;
/// See [`PRINT_AGENT_STEPS`].
pub const PRINT_BYTES: f64 = 1e9;

/// The cost of flying every variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Σ agents × steps.
    pub agent_steps: f64,
    /// Projected bytes of the time series.
    pub bytes: f64,
    /// Projected wall time (s) at [`RATE_PER_THREAD`] on `threads`.
    pub seconds: f64,
}

/// Estimates the cost of `variants` on `threads` worker threads.
pub fn estimate(variants: &[Variant], threads: usize) -> Cost {
    let mut c = Cost {
        agent_steps: 0.0,
        bytes: 0.0,
        seconds: 0.0,
    };
    for v in variants {
        let f = &v.file;
        let agents = f.agent_offsets().len() as f64;
        let steps = f.steps() as f64;
        let recorded = f.output.agents.as_ref().map_or(agents, |a| a.len() as f64);
        let columns = 2 + f.output.column_indices().len();
        let per_value = match f.output.format {
            OutputFormat::Csv => CSV_BYTES,
            // MCAP's JSON messages: about CSV's size (an estimate)
            OutputFormat::Parquet => PARQUET_BYTES,
            OutputFormat::Mcap => CSV_BYTES,
        };
        let rows = recorded * (steps / f.simulation.output_every as f64 + 1.0);
        // worlds below 64 agents step on one thread (docs/scenarios.md, `parallel`)
        let used = if agents >= 64.0 && f.simulation.parallel {
            threads.max(1) as f64
        } else {
            1.0
        };
        c.agent_steps += agents * steps;
        c.bytes += rows * columns as f64 * per_value;
        c.seconds += agents * steps / (RATE_PER_THREAD * used);
    }
    c
}

/// Bytes free for `dir` (its nearest existing ancestor), from `df -Pk`; None if `df`
/// cannot say.
fn free_bytes(dir: &Path) -> Option<f64> {
    let mut at = dir;
    while !at.exists() {
        at = at.parent().filter(|p| !p.as_os_str().is_empty())?;
    }
    let out = std::process::Command::new("df")
        .arg("-Pk")
        .arg(at)
        .output()
        .ok()?;
    let text = String::from_utf8_lossy(&out.stdout);
    let kb: f64 = text
        .lines()
        .nth(1)?
        .split_whitespace()
        .nth(3)?
        .parse()
        .ok()?;
    Some(kb * 1024.0)
}

fn bytes(b: f64) -> String {
    match b {
        b if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        b if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        b if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        b => format!("{:.0} kB", b / 1e3),
    }
}

fn duration(s: f64) -> String {
    match s {
        s if s >= 7200.0 => format!("{:.1} h", s / 3600.0),
        s if s >= 120.0 => format!("{:.0} min", s / 60.0),
        s => format!("{s:.0} s"),
    }
}

/// Prints the estimate of a large run on stderr and refuses one whose output the disk at
/// `out` cannot hold, unless `yes`.
pub fn check(variants: &[Variant], out: &Path, yes: bool) -> Result<(), Failure> {
    let threads = rayon::current_num_threads();
    let c = estimate(variants, threads);
    let free = free_bytes(out);
    let too_big = free.is_some_and(|f| c.bytes > f);
    if c.agent_steps < PRINT_AGENT_STEPS && c.bytes < PRINT_BYTES && !too_big {
        return Ok(());
    }
    eprintln!(
        "this run: {:.3e} agent-steps, ≈ {} of time series, ≈ {} on {threads} thread{} (at \
         {:.2} M agent-steps/s per thread, measured in docs/performance.md; an estimate)",
        c.agent_steps,
        bytes(c.bytes),
        duration(c.seconds),
        if threads == 1 { "" } else { "s" },
        RATE_PER_THREAD / 1e6
    );
    match free {
        None => eprintln!("warning: cannot tell the free disk space (`df` failed)"),
        Some(f) if too_big && !yes => {
            return Err(Failure::input(anyhow!(
                "the output (≈ {}) would not fit on the disk at {} ({} free): record less \
                 (`simulation.output_every`, `output.agents`, `output.columns`, `output.format = \
                 \"parquet\"`) or pass --yes to run anyway",
                bytes(c.bytes),
                out.display(),
                bytes(f)
            )));
        }
        Some(f) => eprintln!("{} free at {}", bytes(f), out.display()),
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_swarm_costs_agents_times_steps() {
        let s = skyform::scenario::Scenario::from_toml(
            "[simulation]\nduration = 2.0\noutput_every = 10\n[initial]\nfrom_reference = true\n\
             [formation.lattice]\ncount = [10, 10, 1]\nspacing = 4.5\n",
        )
        .unwrap();
        let c = estimate(&s.variants, 2);
        // 100 agents × 2000 steps; 100 × 201 rows × 39 columns × 16 B
        assert_eq!(c.agent_steps, 2e5);
        assert_eq!(c.bytes, 100.0 * 201.0 * 39.0 * 16.0);
        assert!((c.seconds - 2e5 / (2.0 * RATE_PER_THREAD)).abs() < 1e-12);
    }
}
