//! The partial result of one shard (`shard.json` beside the inputs and each variant's
//! `samples.csv`), and the merge's reading of shard directories back into one plan and its
//! rows.

use super::samples::{read_samples, write_samples};
use super::{create, header, variant_dir, write_inputs, RunInfo};
use crate::commands::montecarlo::Plan;
use crate::output::write_json;
use crate::Failure;
use anyhow::{anyhow, Context};
use serde::{Deserialize, Serialize};
use skyform::montecarlo::SampleResult;
use std::path::{Path, PathBuf};

/// `shard.json` of a partial result.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct ShardInfo {
    shard: u64,
    of: u64,
}

/// Writes the partial result of shard k of m.
pub(crate) fn write_shard(
    dir: &Path,
    plan: &Plan,
    k: u64,
    m: u64,
    rows: &[Vec<SampleResult>],
) -> Result<(), Failure> {
    write_inputs(dir, plan)?;
    write_json(&dir.join("shard.json"), &ShardInfo { shard: k, of: m })?;
    for (v, rows) in rows.iter().enumerate() {
        let vdir = variant_dir(dir, plan, v);
        create(&vdir)?;
        write_samples(&vdir.join("samples.csv"), &header(plan, v), rows)?;
    }
    Ok(())
}

fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, Failure> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read {} (is it a shard directory?)", path.display()))
        .map_err(Failure::input)?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a shard's file", path.display()))
        .map_err(Failure::input)
}

/// Reads shard directories back: the plan and every row, checked for consistency.
pub(crate) fn read_shards(dirs: &[PathBuf]) -> Result<(Plan, Vec<Vec<SampleResult>>), Failure> {
    let bad = |m: String| Failure::input(anyhow!("merge: {m}"));
    let mut shards = Vec::new();
    for d in dirs {
        let info: RunInfo = read_json(&d.join("run.json"))?;
        let shard: ShardInfo = read_json(&d.join("shard.json"))?;
        let text = std::fs::read_to_string(d.join("scenario.toml"))
            .with_context(|| format!("cannot read {}", d.join("scenario.toml").display()))
            .map_err(Failure::input)?;
        shards.push((d, info, shard, text));
    }
    let (d0, info0, shard0, text0) = &shards[0];
    for (d, info, shard, text) in &shards[1..] {
        let what = if text != text0 {
            Some("scenario (scenario.toml)")
        } else if info.seed != info0.seed {
            Some("seed")
        } else if info.samples != info0.samples {
            Some("samples")
        } else if info.set != info0.set {
            Some("--set")
        } else if shard.of != shard0.of {
            Some("shard count M")
        } else {
            None
        };
        if let Some(what) = what {
            return Err(bad(format!(
                "{} and {} differ in {what}; only shards of one run (same scenario, --set, seed, samples and M) can be merged",
                d0.display(),
                d.display()
            )));
        }
    }
    let m = shard0.of;
    let mut seen = vec![None; m as usize];
    for (d, _, shard, _) in &shards {
        if shard.shard >= m {
            return Err(bad(format!(
                "{}: shard {} is out of range; allowed 0 <= K < M = {m}",
                d.display(),
                shard.shard
            )));
        }
        if let Some(prev) = seen[shard.shard as usize].replace(*d) {
            return Err(bad(format!(
                "shard {} is given twice ({} and {}); give each shard 0..{} once",
                shard.shard,
                prev.display(),
                d.display(),
                m - 1
            )));
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(bad(format!(
            "shard {k} of {m} is missing; give each shard 0..{} once",
            m - 1
        )));
    }
    let path = d0.join("scenario.toml");
    let plan = Plan::new(
        &path,
        &info0.scenario,
        text0.clone(),
        info0.set.clone(),
        Some(info0.seed),
        Some(info0.samples),
    )?;
    let mut rows = vec![Vec::new(); plan.variants.len()];
    for (d, _, _, _) in &shards {
        for (v, out) in rows.iter_mut().enumerate() {
            let p = variant_dir(d, &plan, v).join("samples.csv");
            out.extend(read_samples(&p, &header(&plan, v))?);
        }
    }
    for out in &mut rows {
        out.sort_by_key(|r| r.sample);
        let ok = out.len() as u64 == plan.samples
            && out.iter().enumerate().all(|(i, r)| r.sample == i as u64);
        if !ok {
            return Err(bad(format!(
                "the shards hold {} rows, not samples 0..{} once each",
                out.len(),
                plan.samples
            )));
        }
    }
    Ok((plan, rows))
}
