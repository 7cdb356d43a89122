//! The paper's figures 4–13 (and Fig. 9b, the §4.3 detour run), drawn from the runs'
//! files in the output folder (`runs/<run>/[<variant>/]timeseries.csv` and
//! `summary.json`), so `skyform plot out/paper` redraws them. `figures.json` lists each
//! figure's source files and columns and the y tick labels of every panel.

use crate::plot::{self, Figure, Panel, Path3, Series, PALETTE};
use crate::record::{self, Table};
use anyhow::{anyhow, Context, Result};
use serde::Serialize;
use std::path::Path;

pub(super) const FIGURES: [(&str, &str); 11] = [
    (
        "fig04_position_error",
        "Fig. 4 — position error, PTSMC vs FTSMC (§4.1)",
    ),
    (
        "fig05_attitude_error",
        "Fig. 5 — attitude error, PTSMC vs FTSMC (§4.1)",
    ),
    ("fig06_lift", "Fig. 6 — lift (thrust) of PTSMC (§4.1)"),
    (
        "fig07_torque",
        "Fig. 7 — attitude command τ of PTSMC (§4.1)",
    ),
    (
        "fig08_disturbance_estimate",
        "Fig. 8 — f_z and its RBF estimate (§4.2)",
    ),
    (
        "fig09_formation_3d",
        "Fig. 9 — planned and flown formation paths (§4.3)",
    ),
    (
        "fig09b_formation_3d_detour",
        "Fig. 9b — the same with skyform's detour virtual force (beyond the paper)",
    ),
    (
        "fig10_z_error",
        "Fig. 10 — z error, PTSMC vs RBF-PTSMC (§4.2)",
    ),
    (
        "fig11_leader_x_error",
        "Fig. 11 — leader x tracking error (§4.3)",
    ),
    (
        "fig12_leader_y_error",
        "Fig. 12 — leader y tracking error (§4.3)",
    ),
    (
        "fig13_leader_z_error",
        "Fig. 13 — leader z tracking error (§4.3)",
    ),
];

/// One run read back from its folder.
pub(crate) struct Run {
    rel: String,
    pub(crate) table: Table,
    pub(crate) summary: serde_json::Value,
}

impl Run {
    fn read(root: &Path, id: &str) -> Result<Self> {
        Self::from_dir(root, &format!("runs/{id}"))
    }

    /// Reads `root/rel` (its time series and summary.json).
    pub(crate) fn from_dir(root: &Path, rel: &str) -> Result<Self> {
        let rel = rel.to_string();
        let dir = root.join(&rel);
        let table = record::read_dir(&dir)?;
        let text = std::fs::read_to_string(dir.join("summary.json"))
            .with_context(|| format!("cannot read {rel}/summary.json"))?;
        Ok(Self {
            rel,
            table,
            summary: serde_json::from_str(&text)?,
        })
    }

    /// (t, value) of column `name` for one agent.
    pub(crate) fn col(&self, agent: usize, name: &str) -> Result<Vec<(f64, f64)>> {
        let t = self.table.get("t").context("no t column")?;
        let a = self.table.get("agent").context("no agent column")?;
        let v = self
            .table
            .get(name)
            .ok_or_else(|| anyhow!("{}: no column {name}", self.rel))?;
        Ok(t.iter()
            .zip(a)
            .zip(v)
            .filter(|((_, a), _)| **a as usize == agent)
            .map(|((t, _), v)| (*t, *v))
            .collect())
    }

    /// `col(a) − col(b)` (attitude error against the filtered reference).
    pub(crate) fn diff(&self, agent: usize, a: &str, b: &str) -> Result<Vec<(f64, f64)>> {
        let (x, y) = (self.col(agent, a)?, self.col(agent, b)?);
        Ok(x.iter().zip(&y).map(|(p, q)| (p.0, p.1 - q.1)).collect())
    }

    pub(crate) fn agents(&self) -> usize {
        self.summary["agents"].as_array().map_or(0, Vec::len)
    }

    fn file(&self) -> String {
        let csv = format!("{}/timeseries.csv", self.rel);
        csv
    }
}

pub(crate) fn line(name: &str, color: usize, points: Vec<(f64, f64)>) -> Series {
    Series {
        name: name.to_string(),
        color: PALETTE[color % PALETTE.len()],
        points,
        dashed: false,
    }
}

pub(crate) fn panel(caption: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        caption: caption.to_string(),
        y_label: y.to_string(),
        series,
        log: false,
    }
}

/// What `figures.json` says about one figure.
#[derive(Serialize)]
struct FigureIndex {
    figure: String,
    title: String,
    sources: Vec<String>,
    columns: Vec<String>,
    y_ticks: Vec<(String, Vec<String>)>,
}

fn save(
    index: &mut Vec<FigureIndex>,
    out: &Path,
    stem: &str,
    fig: Figure,
    runs: &[&Run],
    columns: &[&str],
) -> Result<()> {
    let y_ticks = plot::save(out, stem, &fig)?;
    index.push(FigureIndex {
        figure: stem.to_string(),
        title: fig.title.clone(),
        sources: runs.iter().map(|r| r.file()).collect(),
        columns: columns.iter().map(|c| c.to_string()).collect(),
        y_ticks,
    });
    Ok(())
}

/// Draws every figure of `root` (a `skyform paper` folder) into `out`.
pub(crate) fn figures(root: &Path, out: &Path) -> Result<()> {
    let r = |id: &str| Run::read(root, id);
    let (p, f) = (r("4.1-ptsmc")?, r("4.1-ftsmc")?);
    let mut index = Vec::new();
    let axes = ["x", "y", "z"];
    let angles = [("roll φ", "roll"), ("pitch θ", "pitch"), ("yaw ψ", "yaw")];
    let mut e_panels = Vec::new();
    for a in axes {
        let c = format!("e{a}");
        e_panels.push(panel(
            &format!("e_{a}"),
            "e (m)",
            vec![
                line("PTSMC", 0, p.col(0, &c)?),
                line("FTSMC", 1, f.col(0, &c)?),
            ],
        ));
    }
    save(
        &mut index,
        out,
        "fig04_position_error",
        Figure {
            title: "Fig. 4: position error P − ξ_d (§4.1)".into(),
            x_label: "t (s)".into(),
            panels: e_panels,
        },
        &[&p, &f],
        &["ex", "ey", "ez"],
    )?;
    let mut a_panels = Vec::new();
    for (name, c) in angles {
        let cf = format!("{c}_f");
        a_panels.push(panel(
            name,
            "e_A (rad)",
            vec![
                line("PTSMC", 0, p.diff(0, c, &cf)?),
                line("FTSMC", 1, f.diff(0, c, &cf)?),
            ],
        ));
    }
    save(
        &mut index,
        out,
        "fig05_attitude_error",
        Figure {
            title: "Fig. 5: attitude error A − x_f against the filtered reference (§4.1)".into(),
            x_label: "t (s)".into(),
            panels: a_panels,
        },
        &[&p, &f],
        &["roll", "pitch", "yaw", "roll_f", "pitch_f", "yaw_f"],
    )?;
    let v = &p.summary["parameters"]["vehicle"];
    let hover = v["mass"].as_f64().unwrap_or(0.0) * v["gravity"].as_f64().unwrap_or(0.0);
    let thrust = p.col(0, "thrust")?;
    let hover_line = Series {
        name: format!("hover m·g = {} N", crate::report::sig3(hover)),
        color: RGBColor(90, 90, 90),
        points: vec![
            (thrust.first().map_or(0.0, |q| q.0), hover),
            (thrust.last().map_or(1.0, |q| q.0), hover),
        ],
        dashed: true,
    };
    save(
        &mut index,
        out,
        "fig06_lift",
        Figure {
            title: "Fig. 6: lift (commanded thrust T) of PTSMC (§4.1)".into(),
            x_label: "t (s)".into(),
            panels: vec![panel(
                "thrust T",
                "T (N)",
                vec![line("PTSMC", 0, thrust), hover_line],
            )],
        },
        &[&p],
        &["thrust"],
    )?;
    let mut t_panels = Vec::new();
    for (name, c) in angles {
        t_panels.push(panel(
            &format!("τ {name}"),
            "τ (rad/s²)",
            vec![line("PTSMC", 0, p.col(0, &format!("tau_{c}"))?)],
        ));
    }
    save(
        &mut index,
        out,
        "fig07_torque",
        Figure {
            title: "Fig. 7: attitude command τ of PTSMC (§4.1)".into(),
            x_label: "t (s)".into(),
            panels: t_panels,
        },
        &[&p],
        &["tau_roll", "tau_pitch", "tau_yaw"],
    )?;
    let (q, rb) = (r("4.2/ptsmc")?, r("4.2/rbf-ptsmc")?);
    save(
        &mut index,
        out,
        "fig08_disturbance_estimate",
        Figure {
            title: "Fig. 8: disturbance f_z and its RBF estimate f̂_z (§4.2)".into(),
            x_label: "t (s)".into(),
            panels: vec![panel(
                "f_z = 1 + 0.5 sin t",
                "f (m/s²)",
                vec![
                    line("f_z (true)", 0, rb.col(0, "fz")?),
                    line("RBF estimate of f_z", 1, rb.col(0, "fz_hat")?),
                ],
            )],
        },
        &[&rb],
        &["fz", "fz_hat"],
    )?;
    let ez = |r: &Run| r.col(0, "ez");
    let mut log_panel = panel(
        "|e_z| on a log scale: the steady error the claim is about",
        "|e_z| (m)",
        vec![line("PTSMC", 0, ez(&q)?), line("RBF-PTSMC", 1, ez(&rb)?)],
    );
    log_panel.log = true;
    save(
        &mut index,
        out,
        "fig10_z_error",
        Figure {
            title: "Fig. 10: z error, PTSMC vs RBF-PTSMC (§4.2)".into(),
            x_label: "t (s)".into(),
            panels: vec![
                panel(
                    "e_z",
                    "e_z (m)",
                    vec![line("PTSMC", 0, ez(&q)?), line("RBF-PTSMC", 1, ez(&rb)?)],
                ),
                log_panel,
            ],
        },
        &[&q, &rb],
        &["ez"],
    )?;
    for (key, stem, label, title) in [
        (
            "4.3",
            "fig09_formation_3d",
            "head-on rule (the paper's eq 16–17)",
            "Fig. 9: planned (dashed) and flown paths, §4.3, head-on rule",
        ),
        (
            "4.3-detour",
            "fig09b_formation_3d_detour",
            "detour rule (skyform, beyond the paper)",
            "Fig. 9b: the same with skyform's detour rule (beyond the paper)",
        ),
    ] {
        let run = r(key)?;
        let paths = paths_3d(&run)?;
        let obstacles = obstacles(&run.summary)?;
        plot::save_3d(out, stem, label, title, &paths, &obstacles)?;
        index.push(FigureIndex {
            figure: stem.into(),
            title: title.into(),
            sources: vec![run.file(), format!("{}/summary.json", run.rel)],
            columns: ["x", "y", "z", "xd", "yd", "zd"].map(String::from).to_vec(),
            y_ticks: Vec::new(),
        });
    }
    let (fm, fd) = (r("4.3")?, r("4.3-detour")?);
    for (k, (stem, n)) in [
        ("fig11_leader_x_error", "x"),
        ("fig12_leader_y_error", "y"),
        ("fig13_leader_z_error", "z"),
    ]
    .into_iter()
    .enumerate()
    {
        let c = format!("e{n}");
        save(
            &mut index,
            out,
            stem,
            Figure {
                title: format!("Fig. {}: leader {n} tracking error P − ξ_d (§4.3)", 11 + k),
                x_label: "t (s)".into(),
                panels: vec![panel(
                    &format!("e_{n}"),
                    &format!("e_{n} (m)"),
                    vec![
                        line("head-on rule", 0, fm.col(0, &c)?),
                        line("detour rule (skyform)", 1, fd.col(0, &c)?),
                    ],
                )],
            },
            &[&fm, &fd],
            &[c.as_str()],
        )?;
    }
    crate::output::write_json(&out.join("figures.json"), &index)
}

/// Planned (dashed) and flown paths of every agent of a run.
pub(crate) fn paths_3d(run: &Run) -> Result<Vec<Path3>> {
    let mut paths = Vec::new();
    for i in 0..run.agents() {
        let who = if i == 0 {
            "leader".to_string()
        } else {
            format!("follower {i}")
        };
        let get = |c: &str| run.col(i, c);
        let tri = |a: Vec<(f64, f64)>, b: Vec<(f64, f64)>, c: Vec<(f64, f64)>| {
            a.iter()
                .zip(&b)
                .zip(&c)
                .map(|((x, y), z)| (x.1, y.1, z.1))
                .collect::<Vec<_>>()
        };
        paths.push(Path3 {
            name: format!("{who} planned ξ_d"),
            color: PALETTE[i % PALETTE.len()],
            light: true,
            points: tri(get("xd")?, get("yd")?, get("zd")?),
        });
        paths.push(Path3 {
            name: format!("{who} flown P"),
            color: PALETTE[i % PALETTE.len()],
            light: false,
            points: tri(get("x")?, get("y")?, get("z")?),
        });
    }
    Ok(paths)
}

/// The run's obstacles as its summary echoes them (`parameters.obstacles`, generated
/// scenes included).
pub(crate) fn obstacles(summary: &serde_json::Value) -> Result<Vec<skyform::planner::Obstacle>> {
    match summary["parameters"].get("obstacles") {
        None | Some(serde_json::Value::Null) => Ok(Vec::new()),
        Some(list) => serde_json::from_value(list.clone())
            .context("summary.json: parameters.obstacles is not a list of obstacles"),
    }
}

use plotters::style::RGBColor;
