//! `skyform sweep`: the scenario once per combination of parameter values, the runs in
//! parallel (results identical to serial: each run is deterministic and the results are
//! put back in combination order), a variant run once when the parameter does not touch
//! it, and a plot of every metric against the swept value.

use super::{default_out, load, parse_assignment, parse_value, run_variant_with, stem};
use crate::output::{write_json, AtomicDir};
use crate::report::{self, SweepColumn, SweepRow};
use crate::{exit, Failure};
use anyhow::{anyhow, Context};
use rayon::prelude::*;
use skyform::metrics::RunSummary;
use skyform::scenario::ScenarioFile;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs the grid of `params` (`PATH=V1,V2,...` each) over the scenario at `path`.
pub fn sweep(
    path: &Path,
    params: &[String],
    out: Option<PathBuf>,
    force: bool,
) -> Result<u8, Failure> {
    let mut axes: Vec<(String, Vec<toml::Value>)> = Vec::new();
    for p in params {
        let (k, vs) = parse_assignment(p)?;
        let values = split_values(&vs)
            .iter()
            .map(|v| parse_value(&k, v))
            .collect::<Result<Vec<_>, _>>()?;
        if values.is_empty() {
            return Err(Failure::input(anyhow!("--param {k}: no values given")));
        }
        if axes.iter().any(|(a, _)| *a == k) {
            return Err(Failure::input(anyhow!(
                "--param {k} is given twice; give every value of a field in one --param \
                 ({k}=V1,V2,...)"
            )));
        }
        axes.push((k, values));
    }
    // Validate every combination before running any.
    let combos = cartesian(&axes);
    let mut scenarios = Vec::new();
    for combo in &combos {
        scenarios.push(load(path, combo)?);
    }
    let out = default_out(out, &format!("sweep-{}", stem(path)));
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    // The distinct runs: a variant whose validated file is the same at two settings (the
    // parameter does not touch it) runs once.
    let mut jobs: Vec<(&ScenarioFile, String)> = Vec::new();
    let mut index: Vec<Vec<usize>> = Vec::new();
    for s in &scenarios {
        let mut row = Vec::new();
        for v in &s.variants {
            let k = match jobs.iter().position(|(f, n)| *f == &v.file && *n == v.name) {
                Some(k) => k,
                None => {
                    jobs.push((&v.file, v.name.clone()));
                    jobs.len() - 1
                }
            };
            row.push(k);
        }
        index.push(row);
    }
    let total = jobs.len();
    let done = AtomicUsize::new(0);
    let start = std::time::Instant::now();
    let results: Vec<Result<RunSummary, Failure>> = jobs
        .par_iter()
        .map(|(file, name)| {
            let r = run_variant_with(file, None, name, None, false);
            let k = done.fetch_add(1, Ordering::SeqCst) + 1;
            crate::output::sweep_progress(k, total, start);
            r
        })
        .collect();
    let results: Vec<RunSummary> = results.into_iter().collect::<Result<_, _>>()?;
    let mut rows = Vec::new();
    for ((combo, scenario), ks) in combos.iter().zip(&scenarios).zip(&index) {
        let label: Vec<String> = combo.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let summaries: Vec<(String, RunSummary)> = scenario
            .variants
            .iter()
            .zip(ks)
            .map(|(v, k)| (v.name.clone(), results[*k].clone()))
            .collect();
        rows.push(SweepRow {
            setting: label.join(" "),
            values: combo
                .iter()
                .map(|(k, v)| (k.clone(), value_text(v)))
                .collect(),
            comparison: report::comparison("", &summaries),
            summaries,
        });
    }
    let measures = report::Measures {
        z: jobs
            .iter()
            .any(|(f, _)| !f.disturbance.is_empty() || f.controller.estimator.is_some()),
        estimator: jobs.iter().any(|(f, _)| f.controller.estimator.is_some()),
        formation: jobs.iter().any(|(f, _)| f.planner.is_some()),
    };
    let cols = report::sweep_columns(measures);
    write_json(&dir.path().join("sweep.json"), &rows)?;
    std::fs::write(
        dir.path().join("sweep.csv"),
        report::sweep_csv(&rows, &cols),
    )
    .context("cannot write sweep.csv")?;
    plots(dir.path(), &rows, &cols)?;
    let final_path = dir.commit()?;
    println!("{}", report::sweep_table(&rows, &cols));
    println!(
        "{} settings × {} variants, {total} distinct runs; results written to {}",
        rows.len(),
        scenarios.first().map_or(0, |s| s.variants.len()),
        final_path.display()
    );
    Ok(if results.iter().any(|s| s.divergence.is_some()) {
        exit::DIVERGED
    } else {
        0
    })
}

/// A swept value as written in a table: strings without their quotes.
fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

/// `sweep_<metric>.png/.svg`: each metric against the first swept value, one line per
/// variant (and per value of the other swept fields).
fn plots(dir: &Path, rows: &[SweepRow], cols: &[&SweepColumn]) -> Result<(), Failure> {
    let Some(first) = rows.first() else {
        return Ok(());
    };
    let Some((x_path, _)) = first.values.first() else {
        return Ok(());
    };
    let xs: Vec<String> = rows.iter().map(|r| r.values[0].1.clone()).collect();
    let mut categories: Vec<String> = Vec::new();
    for x in &xs {
        if !categories.contains(x) {
            categories.push(x.clone());
        }
    }
    let numeric: Option<Vec<f64>> = categories.iter().map(|x| x.parse().ok()).collect();
    for c in cols {
        let mut lines: Vec<crate::plot::CurveSeries> = Vec::new();
        for r in rows {
            let x = match &numeric {
                Some(v) => {
                    v[categories
                        .iter()
                        .position(|c| *c == r.values[0].1)
                        .unwrap_or(0)]
                }
                None => categories
                    .iter()
                    .position(|c| *c == r.values[0].1)
                    .unwrap_or(0) as f64,
            };
            for (name, s) in &r.summaries {
                let rest: Vec<String> = r.values[1..]
                    .iter()
                    .map(|(p, v)| format!("{p}={v}"))
                    .collect();
                let key = if rest.is_empty() {
                    name.clone()
                } else {
                    format!("{name} {}", rest.join(" "))
                };
                let y = if s.divergence.is_some() {
                    None
                } else {
                    c.value(s)
                };
                match lines.iter_mut().find(|l| l.name == key) {
                    Some(l) => l.points.push((x, y)),
                    None => lines.push(crate::plot::CurveSeries {
                        name: key,
                        points: vec![(x, y)],
                    }),
                }
            }
        }
        let fig = crate::plot::Curves {
            title: format!("{} vs {x_path}", c.label),
            x_label: crate::plot::labels::parameter(x_path),
            y_label: c.label.to_string(),
            categories: numeric.is_none().then(|| categories.clone()),
            series: lines,
            note: "gaps: the run diverged or the metric does not apply".into(),
        };
        crate::plot::save_curves(dir, &format!("sweep_{}", c.name), &fig).map_err(Failure::from)?;
    }
    Ok(())
}

/// Splits `1,3,[1,2],"a,b"` at top-level commas.
fn split_values(s: &str) -> Vec<String> {
    let (mut out, mut cur, mut depth, mut quoted) = (Vec::new(), String::new(), 0i32, false);
    for c in s.chars() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                out.push(std::mem::take(&mut cur));
                continue;
            }
            _ => {}
        }
        cur.push(c);
    }
    if !cur.trim().is_empty() {
        out.push(cur);
    }
    out.into_iter()
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .collect()
}

fn cartesian(axes: &[(String, Vec<toml::Value>)]) -> Vec<Vec<(String, toml::Value)>> {
    let mut combos = vec![Vec::new()];
    for (k, values) in axes {
        combos = combos
            .into_iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut c = c.clone();
                    c.push((k.clone(), v.clone()));
                    c
                })
            })
            .collect();
    }
    combos
}
