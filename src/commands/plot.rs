//! `skyform plot DIR…`: redraws figures from the files of any output folder — a run
//! (per-agent time series, 3-D paths with the obstacles), a run with variants (each
//! variant, and their position errors overlaid), a sweep (each metric against the swept
//! value, from sweep.csv), a `skyform montecarlo` folder (the within-bound rate against e0,
//! from each variant's montecarlo.json), or a `skyform paper` folder (its figures 4–13).

use super::paper::figures::{self, line, obstacles, panel, paths_3d, Run};
use crate::output::AtomicDir;
use crate::plot::{self, CurveSeries, Curves, Figure, Series};
use crate::Failure;
use anyhow::{anyhow, bail, Context, Result};
use plotters::style::RGBColor;
use std::path::{Path, PathBuf};

/// At most this many agents get a line of their own in a time-series figure.
const MAX_LINES: usize = 8;

/// Redraws the figures of every folder in `dirs`.
pub fn plot(dirs: &[PathBuf], out: Option<PathBuf>, force: bool) -> Result<u8, Failure> {
    for d in dirs {
        if !d.is_dir() {
            return Err(Failure::input(anyhow!(
                "{} is not a folder (give skyform output folders)",
                d.display()
            )));
        }
        if kind(d).is_none() {
            return Err(Failure::input(anyhow!(
                "{} is not a skyform output folder: it has none of summary.json, \
                 comparison.json, sweep.csv, claims.json",
                d.display()
            )));
        }
    }
    for d in dirs {
        let target = match (&out, dirs.len()) {
            (Some(o), 1) => o.clone(),
            (Some(o), _) => o.join(d.file_name().unwrap_or(d.as_os_str())),
            (None, _) => d.join("plots"),
        };
        let dir = AtomicDir::create(&target, force).map_err(Failure::input)?;
        draw(d, dir.path()).with_context(|| format!("cannot draw {}", d.display()))?;
        let path = dir.commit()?;
        println!("figures of {} written to {}", d.display(), path.display());
    }
    Ok(0)
}

enum Kind {
    Paper,
    MonteCarlo,
    Sweep,
    Variants,
    Run,
}

fn kind(d: &Path) -> Option<Kind> {
    if d.join("claims.json").exists() && d.join("runs").is_dir() {
        Some(Kind::Paper)
    } else if d.join("run.json").exists() && d.join("scenario.toml").exists() {
        Some(Kind::MonteCarlo)
    } else if d.join("sweep.csv").exists() {
        Some(Kind::Sweep)
    } else if d.join("comparison.json").exists() {
        Some(Kind::Variants)
    } else if d.join("summary.json").exists() {
        Some(Kind::Run)
    } else {
        None
    }
}

fn draw(d: &Path, out: &Path) -> Result<()> {
    match kind(d) {
        Some(Kind::Paper) => figures::figures(d, out),
        Some(Kind::MonteCarlo) => montecarlo(d, out),
        Some(Kind::Sweep) => sweep(d, out),
        Some(Kind::Variants) => variants(d, out),
        Some(Kind::Run) => run(&Run::from_dir(d, ".")?, out, ""),
        None => bail!("not an output folder"),
    }
}

/// A Monte Carlo folder: the within-bound rate against e0, per variant, from each
/// variant's `montecarlo.json` (the folder itself without variants).
fn montecarlo(d: &Path, out: &Path) -> Result<()> {
    let read = |p: &Path| -> Result<serde_json::Value> {
        let text =
            std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))?;
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", p.display()))
    };
    let run = read(&d.join("run.json"))?;
    let scenario = run["scenario"].as_str().unwrap_or_default().to_string();
    let names: Vec<String> = run["variants"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|v| v.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    let mut tallies = Vec::new();
    if d.join("montecarlo.json").exists() || names.is_empty() {
        let t = serde_json::from_value(read(&d.join("montecarlo.json"))?)?;
        tallies.push((scenario.clone(), t));
    } else {
        for n in names {
            let t = serde_json::from_value(read(&d.join(&n).join("montecarlo.json"))?)
                .with_context(|| format!("{n}/montecarlo.json"))?;
            tallies.push((n, t));
        }
    }
    super::montecarlo::figure::success_vs_e0(out, &scenario, &tallies)
}

/// The variant folders of a run with variants, in comparison.json order.
fn variants(d: &Path, out: &Path) -> Result<()> {
    let cmp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("comparison.json"))?)?;
    let names: Vec<String> = cmp["variants"]
        .as_array()
        .map(|v| {
            v.iter()
                .filter_map(|r| r["name"].as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let mut runs = Vec::new();
    for n in &names {
        let r = Run::from_dir(d, n)?;
        run(&r, out, &format!("{n}_"))?;
        runs.push((n, r));
    }
    let mut panels = Vec::new();
    for a in ["x", "y", "z"] {
        let mut series = Vec::new();
        for (k, (n, r)) in runs.iter().enumerate() {
            series.push(line(n, k, r.col(0, &format!("e{a}"))?));
        }
        panels.push(panel(&format!("e_{a}"), "e (m)", series));
    }
    plot::save(
        out,
        "variants_position_error",
        &Figure {
            title: "position error P − ξ_d of agent 0, every variant".into(),
            x_label: "t (s)".into(),
            panels,
        },
    )?;
    Ok(())
}

/// The agents drawn with a line of their own: all up to [`MAX_LINES`], else the ones
/// with the largest position error.
fn shown_agents(r: &Run) -> Vec<usize> {
    let n = r.agents();
    if n <= MAX_LINES {
        return (0..n).collect();
    }
    let mut worst: Vec<(f64, usize)> = r.summary["agents"]
        .as_array()
        .map(|list| {
            list.iter()
                .enumerate()
                .map(|(i, a)| {
                    let m = a["position"]
                        .as_array()
                        .map(|p| {
                            p.iter()
                                .filter_map(|x| x["max_abs"].as_f64())
                                .fold(0.0, f64::max)
                        })
                        .unwrap_or(0.0);
                    (m, i)
                })
                .collect()
        })
        .unwrap_or_default();
    worst.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut v: Vec<usize> = worst.iter().take(MAX_LINES).map(|w| w.1).collect();
    v.sort_unstable();
    v
}

/// The figures of one run folder (`prefix` names the variant).
fn run(r: &Run, out: &Path, prefix: &str) -> Result<()> {
    let agents = shown_agents(r);
    let n = r.agents();
    let who = if agents.len() < n {
        format!(
            " — the {} agents with the largest error of {n}",
            agents.len()
        )
    } else {
        String::new()
    };
    let has = |c: &str| r.table.get(c).is_some();
    let name = |i: usize| format!("agent {i}");
    let figure = |stem: &str,
                  title: &str,
                  y: &str,
                  cols: &[(&str, &str)],
                  diff: Option<&[&str]>|
     -> Result<()> {
        if !cols.iter().all(|(c, _)| has(c)) {
            return Ok(()); // the columns were not recorded (output.columns)
        }
        let mut panels = Vec::new();
        for (k, (c, caption)) in cols.iter().enumerate() {
            let mut series = Vec::new();
            for (j, i) in agents.iter().enumerate() {
                let pts = match diff {
                    Some(d) if has(d[k]) => r.diff(*i, c, d[k])?,
                    _ => r.col(*i, c)?,
                };
                series.push(line(&name(*i), j, pts));
            }
            panels.push(panel(caption, y, series));
        }
        let fig = Figure {
            title: format!("{title}{who}"),
            x_label: "t (s)".into(),
            panels,
        };
        if !plot::all_zero(&fig) {
            plot::save(out, &format!("{prefix}{stem}"), &fig)?;
        }
        Ok(())
    };
    figure(
        "position_error",
        "position error P − ξ_d",
        "e (m)",
        &[("ex", "e_x"), ("ey", "e_y"), ("ez", "e_z")],
        None,
    )?;
    figure(
        "attitude_error",
        "attitude error A − x_f against the filtered reference",
        "e_A (rad)",
        &[("roll", "roll φ"), ("pitch", "pitch θ"), ("yaw", "yaw ψ")],
        Some(&["roll_f", "pitch_f", "yaw_f"]),
    )?;
    figure(
        "torque",
        "attitude command τ",
        "τ (rad/s²)",
        &[
            ("tau_roll", "τ roll"),
            ("tau_pitch", "τ pitch"),
            ("tau_yaw", "τ yaw"),
        ],
        None,
    )?;
    figure(
        "disturbance",
        "z disturbance f_z and its estimate f̂_z",
        "f (m/s²)",
        &[("fz", "f_z (true)"), ("fz_hat", "estimate of f_z")],
        None,
    )?;
    if has("thrust") {
        let v = &r.summary["parameters"]["vehicle"];
        let hover = v["mass"].as_f64().unwrap_or(0.0) * v["gravity"].as_f64().unwrap_or(0.0);
        let mut series = Vec::new();
        let mut span = (f64::INFINITY, f64::NEG_INFINITY);
        for (j, i) in agents.iter().enumerate() {
            let pts = r.col(*i, "thrust")?;
            if let (Some(a), Some(b)) = (pts.first(), pts.last()) {
                span = (span.0.min(a.0), span.1.max(b.0));
            }
            series.push(line(&name(*i), j, pts));
        }
        if span.0.is_finite() {
            series.push(Series {
                name: format!("hover m·g = {} N", crate::report::sig3(hover)),
                color: RGBColor(90, 90, 90),
                points: vec![(span.0, hover), (span.1, hover)],
                dashed: true,
            });
        }
        plot::save(
            out,
            &format!("{prefix}thrust"),
            &Figure {
                title: format!("commanded thrust T{who}"),
                x_label: "t (s)".into(),
                panels: vec![panel("thrust T", "T (N)", series)],
            },
        )?;
    }
    let obstacles = obstacles(&r.summary)?;
    let xyz = ["x", "y", "z", "xd", "yd", "zd"];
    if (n > 1 || !obstacles.is_empty()) && xyz.iter().all(|c| has(c)) {
        let mut paths = paths_3d(r)?;
        if n > MAX_LINES {
            paths.retain(|p| {
                agents.iter().any(|i| {
                    let tag = if *i == 0 {
                        "leader ".to_string()
                    } else {
                        format!("follower {i} ")
                    };
                    p.name.starts_with(&tag)
                })
            });
        }
        plot::save_3d(
            out,
            &format!("{prefix}paths_3d"),
            prefix.trim_end_matches('_'),
            &format!("planned (dashed) and flown paths{who}"),
            &paths,
            &obstacles,
        )?;
    }
    Ok(())
}

/// Each metric column of `sweep.csv` against the first swept value.
fn sweep(d: &Path, out: &Path) -> Result<()> {
    let mut r = csv::Reader::from_path(d.join("sweep.csv"))?;
    let header: Vec<String> = r.headers()?.iter().map(String::from).collect();
    let variant = header
        .iter()
        .position(|h| h == "variant")
        .context("sweep.csv has no variant column")?;
    let status = variant + 1;
    let rows: Vec<Vec<String>> = r
        .records()
        .map(|x| x.map(|x| x.iter().map(String::from).collect()))
        .collect::<Result<_, _>>()?;
    if variant < 2 {
        bail!("sweep.csv has no swept-value column");
    }
    let x_path = header[1].clone();
    let mut categories: Vec<String> = Vec::new();
    for row in &rows {
        if !categories.contains(&row[1]) {
            categories.push(row[1].clone());
        }
    }
    let numeric: Option<Vec<f64>> = categories.iter().map(|c| c.parse().ok()).collect();
    let metrics: Vec<usize> = (status + 1..header.len())
        .filter(|k| !header[*k].starts_with("divergence"))
        .collect();
    for m in metrics {
        let mut lines: Vec<CurveSeries> = Vec::new();
        for row in &rows {
            let k = categories.iter().position(|c| *c == row[1]).unwrap_or(0);
            let x = numeric.as_ref().map_or(k as f64, |v| v[k]);
            let rest: Vec<String> = (2..variant)
                .map(|j| format!("{}={}", header[j], row[j]))
                .collect();
            let key = if rest.is_empty() {
                row[variant].clone()
            } else {
                format!("{} {}", row[variant], rest.join(" "))
            };
            let y = row[m].parse::<f64>().ok();
            match lines.iter_mut().find(|l| l.name == key) {
                Some(l) => l.points.push((x, y)),
                None => lines.push(CurveSeries {
                    name: key,
                    points: vec![(x, y)],
                }),
            }
        }
        plot::save_curves(
            out,
            &format!("sweep_{}", header[m]),
            &Curves {
                title: format!("{} vs {x_path}", header[m]),
                x_label: plot::labels::parameter(&x_path),
                y_label: crate::report::column_label(&header[m])
                    .map_or_else(|| header[m].clone(), str::to_string),
                categories: numeric.is_none().then(|| categories.clone()),
                series: lines,
                note: "from sweep.csv; gaps: the run diverged or the metric does not apply".into(),
            },
        )?;
    }
    Ok(())
}
