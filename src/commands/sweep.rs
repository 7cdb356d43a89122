//! `skyform sweep`: the scenario once per combination of parameter values.

use super::{default_out, load, parse_assignment, parse_value, run_variant, stem};
use crate::output::{write_json, AtomicDir};
use crate::report;
use crate::Failure;
use anyhow::anyhow;
use std::path::{Path, PathBuf};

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
    let mut rows = Vec::new();
    for (combo, scenario) in combos.iter().zip(&scenarios) {
        let label: Vec<String> = combo.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let mut results = Vec::new();
        for v in &scenario.variants {
            results.push((v.name.clone(), run_variant(&v.file, None, &v.name, None)?));
        }
        rows.push(report::SweepRow {
            setting: label.join(" "),
            comparison: report::comparison("", &results),
        });
    }
    write_json(&dir.path().join("sweep.json"), &rows)?;
    std::fs::write(dir.path().join("sweep.csv"), report::sweep_csv(&rows))
        .map_err(|e| Failure::from(anyhow!("cannot write sweep.csv: {e}")))?;
    let final_path = dir.commit()?;
    println!("{}", report::sweep_table(&rows));
    println!("results written to {}", final_path.display());
    Ok(0)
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
