//! `skyform export RUN_DIR --mcap FILE`: a run folder as MCAP for Foxglove
//! (docs/foxglove.md). The file is written beside its destination and renamed into place,
//! so a failed export leaves nothing behind.

use crate::foxglove::McapSink;
use crate::record::{self, Table};
use crate::replay::summary::read_summary;
use crate::Failure;
use anyhow::{anyhow, bail, Context, Result};
use std::path::{Path, PathBuf};

/// What was written.
pub struct Written {
    /// Agents.
    pub agents: usize,
    /// Frames (distinct times).
    pub frames: usize,
    /// Messages.
    pub messages: u64,
    /// Bytes.
    pub bytes: u64,
}

/// Checks that `dir` is one skyform run (summary.json and a time series) and reads it.
fn read_run(dir: &Path) -> Result<(Table, Vec<skyform::planner::apf::Obstacle>)> {
    if !dir.is_dir() {
        bail!("{} is not a run folder (no such directory)", dir.display());
    }
    let summary = dir.join("summary.json");
    if !summary.is_file() {
        let variants: Vec<String> = std::fs::read_dir(dir)
            .into_iter()
            .flatten()
            .flatten()
            .filter(|e| e.path().join("summary.json").is_file())
            .filter_map(|e| e.file_name().to_str().map(str::to_string))
            .collect::<std::collections::BTreeSet<_>>()
            .into_iter()
            .collect();
        match variants.first() {
            None => bail!(
                "{} has no summary.json: not a skyform run folder",
                dir.display()
            ),
            Some(v) => bail!(
                "{} has no summary.json; it holds the variants {}: pass one of them, e.g. {}",
                dir.display(),
                variants.join(", "),
                dir.join(v).display()
            ),
        }
    }
    let s = read_summary(&summary)?;
    let table = record::read_dir(dir)?;
    Ok((table, s.parameters.obstacles))
}

/// Feeds every row of `table` to a new MCAP file at `path`.
fn write_table(
    path: &Path,
    table: &Table,
    obstacles: &[skyform::planner::apf::Obstacle],
) -> Result<(usize, usize, u64)> {
    let (Some(t), Some(agent)) = (table.get("t"), table.get("agent")) else {
        bail!("the time series has no `t` or `agent` column");
    };
    let names: Vec<&str> = table.names[2..].iter().map(String::as_str).collect();
    let mut sink = McapSink::create(path, &names, obstacles)?;
    let mut values = vec![0.0; names.len()];
    let mut agents = std::collections::BTreeSet::new();
    let mut frames = 0usize;
    let mut last_t = f64::NAN;
    for (row, (&time, &a)) in t.iter().zip(agent).enumerate() {
        for (v, col) in values.iter_mut().zip(&table.columns[2..]) {
            *v = col[row];
        }
        if !(a >= 0.0 && a.fract() == 0.0) {
            bail!("row {}: agent {a} is not an agent index", row + 2);
        }
        if time != last_t {
            frames += 1;
            last_t = time;
        }
        agents.insert(a as u64);
        sink.frame(time, a as u64, &values)
            .with_context(|| format!("row {} (t = {time} s)", row + 2))?;
    }
    let messages = sink.finish()?;
    Ok((agents.len(), frames, messages))
}

/// Writes the run in `run_dir` to `out` as MCAP. Any problem is bad input (exit 2) and
/// leaves no file.
pub fn write(run_dir: &Path, out: &Path) -> Result<Written, Failure> {
    let (table, obstacles) = read_run(run_dir).map_err(Failure::input)?;
    if out.is_dir() {
        return Err(Failure::input(anyhow!(
            "{} is a directory; --mcap takes a file name",
            out.display()
        )));
    }
    let name = out
        .file_name()
        .and_then(|n| n.to_str())
        .with_context(|| format!("output path {} has no file name", out.display()))
        .map_err(Failure::input)?;
    let parent = out
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(parent)
        .with_context(|| format!("cannot create {}", parent.display()))
        .map_err(Failure::input)?;
    let temp = parent.join(format!(".{name}.partial-{}", std::process::id()));
    let result = write_table(&temp, &table, &obstacles)
        .with_context(|| format!("cannot write {}", out.display()))
        .and_then(|(agents, frames, messages)| {
            std::fs::rename(&temp, out)
                .with_context(|| format!("cannot move the MCAP file to {}", out.display()))?;
            Ok((agents, frames, messages))
        });
    match result {
        Ok((agents, frames, messages)) => {
            crate::output::add_to_manifest(out)?;
            Ok(Written {
                agents,
                frames,
                messages,
                bytes: std::fs::metadata(out).map_or(0, |m| m.len()),
            })
        }
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(Failure::input(e))
        }
    }
}

/// `skyform export RUN_DIR --mcap FILE`.
pub fn export(run_dir: &Path, mcap: PathBuf) -> Result<u8, Failure> {
    let w = write(run_dir, &mcap)?;
    println!(
        "MCAP of {} agents, {} frames, {} messages, {:.1} MB: {} (open it in Foxglove, \
         docs/foxglove.md)",
        w.agents,
        w.frames,
        w.messages,
        w.bytes as f64 / 1e6,
        mcap.display()
    );
    Ok(0)
}
