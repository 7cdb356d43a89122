//! The paper's figures 4–13 (and Fig. 9b, the §4.3 detour run) drawn from the runs'
//! in-memory traces.

use super::{AgentTrace, RunResult, Trace};
use crate::plot::{self, Figure, Panel, Path3, Series, PALETTE};
use anyhow::anyhow;
use std::collections::BTreeMap;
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

fn series(name: &str, color: usize, t: &[f64], y: impl Iterator<Item = f64>) -> Series {
    Series {
        name: name.to_string(),
        color: PALETTE[color],
        points: t.iter().copied().zip(y).collect(),
    }
}

pub(super) fn figures(dir: &Path, results: &BTreeMap<String, RunResult>) -> anyhow::Result<()> {
    let r = |k: &str| results.get(k).ok_or_else(|| anyhow!("run {k} missing"));
    let (p, f) = (&r("4.1-ptsmc")?.trace, &r("4.1-ftsmc")?.trace);
    let axes = ["x", "y", "z"];
    let angles = ["roll φ", "pitch θ", "yaw ψ"];
    let two = |title: &str,
               y: &str,
               names: [&str; 3],
               get: &dyn Fn(&AgentTrace, usize) -> Vec<f64>,
               a: &Trace,
               b: &Trace,
               la: &str,
               lb: &str| Figure {
        title: title.to_string(),
        x_label: "t (s)".into(),
        panels: (0..3)
            .map(|k| Panel {
                caption: names[k].to_string(),
                y_label: y.to_string(),
                series: vec![
                    series(la, 0, &a.t, get(&a.agents[0], k).into_iter()),
                    series(lb, 1, &b.t, get(&b.agents[0], k).into_iter()),
                ],
            })
            .collect(),
    };
    let e = |a: &AgentTrace, k: usize| a.e.iter().map(|v| v[k]).collect::<Vec<_>>();
    let att = |a: &AgentTrace, k: usize| a.att.iter().map(|v| v[k]).collect::<Vec<_>>();
    plot::save(
        dir,
        "fig04_position_error",
        &two(
            "Fig. 4: position error (§4.1)",
            "e (m)",
            [axes[0], axes[1], axes[2]].map(|a| a),
            &e,
            p,
            f,
            "PTSMC",
            "FTSMC",
        ),
    )?;
    plot::save(
        dir,
        "fig05_attitude_error",
        &two(
            "Fig. 5: attitude error against the filtered reference (§4.1)",
            "e_A (rad)",
            angles,
            &att,
            p,
            f,
            "PTSMC",
            "FTSMC",
        ),
    )?;
    let a0 = &p.agents[0];
    plot::save(
        dir,
        "fig06_lift",
        &Figure {
            title: "Fig. 6: lift of PTSMC (§4.1)".into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                caption: "thrust T".into(),
                y_label: "T (N)".into(),
                series: vec![series("PTSMC", 0, &p.t, a0.thrust.iter().copied())],
            }],
        },
    )?;
    plot::save(
        dir,
        "fig07_torque",
        &Figure {
            title: "Fig. 7: attitude command τ of PTSMC (§4.1)".into(),
            x_label: "t (s)".into(),
            panels: (0..3)
                .map(|k| Panel {
                    caption: format!("τ {}", angles[k]),
                    y_label: "τ (rad/s²)".into(),
                    series: vec![series("PTSMC", 0, &p.t, a0.tau.iter().map(|v| v[k]))],
                })
                .collect(),
        },
    )?;
    let (q, rb) = (&r("4.2/ptsmc")?.trace, &r("4.2/rbf-ptsmc")?.trace);
    let b0 = &rb.agents[0];
    plot::save(
        dir,
        "fig08_disturbance_estimate",
        &Figure {
            title: "Fig. 8: disturbance f_z and its RBF estimate (§4.2)".into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                caption: "f_z = 1 + 0.5 sin t".into(),
                y_label: "f (m/s²)".into(),
                series: vec![
                    series("f_z (true)", 0, &rb.t, b0.fz.iter().copied()),
                    series("f̂_z (RBF)", 1, &rb.t, b0.fz_hat.iter().copied()),
                ],
            }],
        },
    )?;
    plot::save(
        dir,
        "fig10_z_error",
        &Figure {
            title: "Fig. 10: z error, PTSMC vs RBF-PTSMC (§4.2)".into(),
            x_label: "t (s)".into(),
            panels: vec![Panel {
                caption: "e_z".into(),
                y_label: "e_z (m)".into(),
                series: vec![
                    series("PTSMC", 0, &q.t, q.agents[0].e.iter().map(|v| v.z)),
                    series("RBF-PTSMC", 1, &rb.t, b0.e.iter().map(|v| v.z)),
                ],
            }],
        },
    )?;
    for (key, stem, title) in [
        (
            "4.3",
            "fig09_formation_3d",
            "Fig. 9: planned and flown paths with the obstacle spheres (§4.3, head-on rule)",
        ),
        (
            "4.3-detour",
            "fig09b_formation_3d_detour",
            "Fig. 9b: the same with skyform's detour virtual force (beyond the paper)",
        ),
    ] {
        let run = r(key)?;
        let mut paths = Vec::new();
        for (i, a) in run.trace.agents.iter().enumerate() {
            let who = if i == 0 {
                "leader".to_string()
            } else {
                format!("follower {i}")
            };
            paths.push(Path3 {
                name: format!("{who} planned"),
                color: PALETTE[i % 4],
                light: true,
                points: a.xd.iter().map(|v| (v.x, v.y, v.z)).collect(),
            });
            paths.push(Path3 {
                name: format!("{who} flown"),
                color: PALETTE[i % 4],
                light: false,
                points: a.p.iter().map(|v| (v.x, v.y, v.z)).collect(),
            });
        }
        let spheres: Vec<([f64; 3], f64)> =
            run.obstacles.iter().map(|o| (o.center, o.radius)).collect();
        plot::save_3d(dir, stem, title, &paths, &spheres)?;
    }
    let (fm, fd) = (&r("4.3")?.trace, &r("4.3-detour")?.trace);
    for (k, (stem, n)) in [
        ("fig11_leader_x_error", "x"),
        ("fig12_leader_y_error", "y"),
        ("fig13_leader_z_error", "z"),
    ]
    .into_iter()
    .enumerate()
    {
        plot::save(
            dir,
            stem,
            &Figure {
                title: format!("Fig. {}: leader {n} tracking error P − ξ_d (§4.3)", 11 + k),
                x_label: "t (s)".into(),
                panels: vec![Panel {
                    caption: format!("e_{n}"),
                    y_label: format!("e_{n} (m)"),
                    series: vec![
                        series(
                            "head-on rule",
                            0,
                            &fm.t,
                            fm.agents[0].e.iter().map(|v| v[k]),
                        ),
                        series(
                            "detour rule (skyform)",
                            1,
                            &fd.t,
                            fd.agents[0].e.iter().map(|v| v[k]),
                        ),
                    ],
                }],
            },
        )?;
    }
    Ok(())
}
