//! `skyform paper`: the paper's three experiments, its figures 4–13 and a report that
//! checks every claim against a measured number.

use super::{default_out, run_into};
use crate::output::{write_json, AtomicDir};
use crate::plot::{self, Figure, Panel, Path3, Series, PALETTE};
use crate::Failure;
use anyhow::{anyhow, Context};
use serde::Serialize;
use skyform::math::Vec3;
use skyform::metrics::RunSummary;
use skyform::scenario::Scenario;
use skyform::sim::{Observer, SimError, StepView};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The shipped scenarios the command runs (embedded: it works from any directory).
/// (run id, scenario file name, its text, boolean overrides).
type RunSpec = (
    &'static str,
    &'static str,
    &'static str,
    &'static [(&'static str, bool)],
);

/// A run as used: id, file, overrides.
type Used = (String, String, Vec<(String, toml::Value)>);

const RUNS: &[RunSpec] = &[
    (
        "4.1-ptsmc",
        "paper-4.1-ptsmc.toml",
        include_str!("../../scenarios/paper-4.1-ptsmc.toml"),
        &[],
    ),
    (
        "4.1-ptsmc-faithful",
        "paper-4.1-ptsmc-faithful.toml",
        include_str!("../../scenarios/paper-4.1-ptsmc-faithful.toml"),
        &[],
    ),
    (
        "4.1-ftsmc",
        "paper-4.1-ftsmc.toml",
        include_str!("../../scenarios/paper-4.1-ftsmc.toml"),
        &[],
    ),
    (
        "4.1-ftsmc-faithful",
        "paper-4.1-ftsmc.toml",
        include_str!("../../scenarios/paper-4.1-ftsmc.toml"),
        &[("controller.guard.uz_floor", false)],
    ),
    (
        "4.2",
        "paper-4.2.toml",
        include_str!("../../scenarios/paper-4.2.toml"),
        &[],
    ),
    (
        "4.2-faithful",
        "paper-4.2.toml",
        include_str!("../../scenarios/paper-4.2.toml"),
        &[("controller.guard.uz_floor", false)],
    ),
    (
        "4.3",
        "paper-4.3.toml",
        include_str!("../../scenarios/paper-4.3.toml"),
        &[],
    ),
    (
        "4.3-faithful",
        "paper-4.3-faithful.toml",
        include_str!("../../scenarios/paper-4.3-faithful.toml"),
        &[],
    ),
];

/// Per-agent signals kept in memory for the figures (at the output decimation).
#[derive(Default)]
struct Trace {
    every: u64,
    t: Vec<f64>,
    agents: Vec<AgentTrace>,
}

#[derive(Default, Clone)]
struct AgentTrace {
    e: Vec<Vec3>,
    att: Vec<Vec3>,
    thrust: Vec<f64>,
    tau: Vec<Vec3>,
    fz: Vec<f64>,
    fz_hat: Vec<f64>,
    p: Vec<Vec3>,
    xd: Vec<Vec3>,
}

impl Observer for Trace {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if !step.step.is_multiple_of(self.every) {
            return Ok(());
        }
        if self.agents.is_empty() {
            self.agents = vec![AgentTrace::default(); step.samples.len()];
        }
        self.t.push(step.t);
        for (a, s) in self.agents.iter_mut().zip(step.samples) {
            a.e.push(s.e);
            a.att.push(s.attitude_err);
            a.thrust.push(s.thrust);
            a.tau.push(s.tau);
            a.fz.push(s.disturbance.z);
            a.fz_hat.push(s.f_hat.z);
            a.p.push(s.kin.position);
            a.xd.push(s.desired.p);
        }
        Ok(())
    }
}

struct RunResult {
    summary: RunSummary,
    trace: Trace,
    /// summary.json relative to the output directory
    source: String,
}

/// Runs everything into `out` (default `./out/paper`). Exits 0 even though the
/// faithful runs diverge: their divergence is a measured result, reported in report.md.
pub fn paper(out: Option<PathBuf>, force: bool) -> Result<u8, Failure> {
    let out = default_out(out, "paper");
    let dir = AtomicDir::create(&out, force).map_err(Failure::input)?;
    let mut results: BTreeMap<String, RunResult> = BTreeMap::new();
    let mut used = Vec::new();
    for (key, file, text, overrides) in RUNS {
        let ov: Vec<(String, toml::Value)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), toml::Value::Boolean(*v)))
            .collect();
        let scenario = Scenario::from_toml_with(text, &ov)
            .map_err(|e| anyhow!("shipped scenario {file} is invalid: {e}"))?;
        used.push((key.to_string(), file.to_string(), ov));
        for v in &scenario.variants {
            let rel = if scenario.has_variants {
                format!("runs/{key}/{}", v.name)
            } else {
                format!("runs/{key}")
            };
            let vdir = dir.path().join(&rel);
            let mut trace = Trace {
                every: v.file.simulation.output_every,
                ..Trace::default()
            };
            let label = format!("{key}/{}", v.name);
            let name = if scenario.name.is_empty() {
                key.to_string()
            } else {
                scenario.name.clone()
            };
            let summary = run_into(&vdir, &name, v, &label, Some(&mut trace))?;
            let id = if scenario.has_variants {
                format!("{key}/{}", v.name)
            } else {
                key.to_string()
            };
            results.insert(
                id,
                RunResult {
                    summary,
                    trace,
                    source: format!("{rel}/summary.json"),
                },
            );
        }
    }
    let get = |k: &str| {
        results
            .get(k)
            .ok_or_else(|| Failure::from(anyhow!("run {k} missing")))
    };
    figures(dir.path(), &results).map_err(Failure::from)?;
    let claims = claims(&get)?;
    write_json(&dir.path().join("claims.json"), &claims)?;
    let report = report_md(&claims, &results, &used);
    std::fs::write(dir.path().join("report.md"), &report).context("cannot write report.md")?;
    let final_path = dir.commit()?;
    println!("{}", claims_table(&claims));
    println!(
        "figures, runs and report.md written to {}",
        final_path.display()
    );
    Ok(0)
}

/// One measured number and where it comes from.
#[derive(Debug, Clone, Serialize)]
pub struct Measured {
    /// The number (NaN when the run never reached it, e.g. an unsettled error).
    pub value: f64,
    /// The claim holds for this setup.
    pub holds: bool,
    /// Text shown in the report.
    pub text: String,
    /// summary.json the number comes from (relative to the output directory).
    pub source: String,
    /// JSON pointer of the number in `source`.
    pub pointer: String,
    /// For ratios: the denominator's file and pointer.
    pub divide_by: Option<(String, String)>,
}

/// One claim of the paper.
#[derive(Debug, Clone, Serialize)]
pub struct Claim {
    /// Short id.
    pub id: &'static str,
    /// The claim.
    pub claim: &'static str,
    /// The paper's number.
    pub paper: &'static str,
    /// How "holds" is decided.
    pub criterion: &'static str,
    /// Faithful setup (the paper as written).
    pub faithful: Option<Measured>,
    /// Robust defaults.
    pub robust: Measured,
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "never".into()
    } else if v == 0.0 || (v.abs() >= 1e-3 && v.abs() < 1e5) {
        format!("{v:.4}")
    } else {
        format!("{v:.4e}")
    }
}

fn status_note(r: &RunResult) -> String {
    match &r.summary.divergence {
        Some(d) => format!(" (diverged at t = {:.3} s: {})", d.t, d.quantity),
        None => String::new(),
    }
}

fn measured(r: &RunResult, value: f64, pointer: String, holds: bool, unit: &str) -> Measured {
    let ok = holds && r.summary.divergence.is_none();
    Measured {
        value,
        holds: ok,
        text: format!("{} {unit}{}", fmt(value), status_note(r)),
        source: r.source.clone(),
        pointer,
        divide_by: None,
    }
}

/// Worst settling time over agent 0's axes of `field` ("position" or "attitude").
fn settle(r: &RunResult, field: &str, bound: f64) -> Measured {
    let a = &r.summary.agents[0];
    let stats = if field == "position" {
        &a.position
    } else {
        &a.attitude
    };
    let (k, v) = stats
        .iter()
        .enumerate()
        .map(|(k, s)| (k, s.settling_time.unwrap_or(f64::NAN)))
        .fold((0, -1.0f64), |(bk, bv), (k, v)| {
            if v.is_nan() || (!bv.is_nan() && v > bv) {
                (k, v)
            } else {
                (bk, bv)
            }
        });
    measured(
        r,
        v,
        format!("/agents/0/{field}/{k}/settling_time"),
        !v.is_nan() && v < bound,
        "s",
    )
}

fn max_after(r: &RunResult, agent: usize) -> (usize, f64) {
    r.summary.agents[agent]
        .position
        .iter()
        .map(|p| p.max_abs_after_bound)
        .enumerate()
        .fold((0, -1.0), |b, (k, v)| if v > b.1 { (k, v) } else { b })
}

fn claims<'a>(get: &dyn Fn(&str) -> Result<&'a RunResult, Failure>) -> Result<Vec<Claim>, Failure> {
    let (p41, p41f, f41, f41f) = (
        get("4.1-ptsmc")?,
        get("4.1-ptsmc-faithful")?,
        get("4.1-ftsmc")?,
        get("4.1-ftsmc-faithful")?,
    );
    let (r42, r42f) = (
        (get("4.2/ptsmc")?, get("4.2/rbf-ptsmc")?),
        (get("4.2-faithful/ptsmc")?, get("4.2-faithful/rbf-ptsmc")?),
    );
    let (p43, p43f) = (get("4.3")?, get("4.3-faithful")?);
    let hover = |r: &RunResult| r.summary.agents[0].peak_thrust_after_1s;
    let mut out = Vec::new();
    out.push(Claim {
        id: "4.1-position-2s",
        claim: "§4.1 PTSMC position error converges within 2 s (bound T_c1 + T_c2 = 5.5 s)",
        paper: "< 2 s",
        criterion: "worst axis settles to 0.01 m before 2 s",
        faithful: Some(settle(p41f, "position", 2.0)),
        robust: settle(p41, "position", 2.0),
    });
    let faster = |p: &RunResult, f: &RunResult| {
        let mut m = settle(p, "position", f64::INFINITY);
        let other = settle(f, "position", f64::INFINITY);
        m.holds = m.holds && (other.value.is_nan() || m.value < other.value);
        m.text = format!("{} (FTSMC: {})", m.text, other.text);
        m
    };
    out.push(Claim {
        id: "4.1-faster-than-ftsmc",
        claim: "§4.1 PTSMC converges faster than FTSMC",
        paper: "faster",
        criterion: "PTSMC's worst position settling time is below FTSMC's",
        faithful: Some(faster(p41f, f41f)),
        robust: faster(p41, f41),
    });
    let smaller = |p: &RunResult, f: &RunResult| {
        let (k, v) = max_after(p, 0);
        let (_, w) = max_after(f, 0);
        let mut m = measured(
            p,
            v,
            format!("/agents/0/position/{k}/max_abs_after_bound"),
            v < w,
            "m",
        );
        m.text = format!("{} (FTSMC: {} m)", m.text, fmt(w));
        m
    };
    out.push(Claim {
        id: "4.1-steady-error-vs-ftsmc",
        claim: "§4.1 PTSMC's steady position error is smaller than FTSMC's",
        paper: "smaller",
        criterion: "max |e| over the axes after 5.5 s is below FTSMC's",
        faithful: Some(smaller(p41f, f41f)),
        robust: smaller(p41, f41),
    });
    out.push(Claim {
        id: "4.1-attitude-1s",
        claim: "§4.1 attitude error converges within 1 s (bound T_c3 + T_c4 = 1.5 s)",
        paper: "< 1 s",
        criterion: "worst axis of A − x_f (filtered reference) settles to 0.01 rad before 1 s",
        faithful: Some(settle(p41f, "attitude", 1.0)),
        robust: settle(p41, "attitude", 1.0),
    });
    let smooth = |r: &RunResult| {
        let v = hover(r);
        let mg = r.summary.agents.first().map_or(0.0, |_| 1.1 * 9.81);
        measured(
            r,
            v,
            "/agents/0/peak_thrust_after_1s".into(),
            v < 1.5 * mg,
            "N",
        )
    };
    out.push(Claim {
        id: "4.1-smooth-lift",
        claim: "§4.1 the lift curve is smooth, without frequent shaking",
        paper: "smooth",
        criterion: "peak thrust after 1 s below 1.5 × hover thrust (16.2 N)",
        faithful: Some(smooth(p41f)),
        robust: smooth(p41),
    });
    let chatter = |r: &RunResult| {
        let v = r.summary.agents[0].peak_tau_after_bound;
        measured(
            r,
            v,
            "/agents/0/peak_tau_after_bound".into(),
            v < 10.0,
            "rad/s²",
        )
    };
    out.push(Claim {
        id: "4.1-small-torque-chattering",
        claim: "§4.1 the torque shows only a small amount of shaking",
        paper: "small",
        criterion: "peak |τ| after 1.5 s below 10 rad/s² (tracking the helix needs < 1)",
        faithful: Some(chatter(p41f)),
        robust: chatter(p41),
    });
    let z_faster = |(p, r): (&RunResult, &RunResult)| {
        let v = r.summary.agents[0].position[2]
            .settling_time
            .unwrap_or(f64::NAN);
        let w = p.summary.agents[0].position[2]
            .settling_time
            .unwrap_or(f64::NAN);
        let mut m = measured(
            r,
            v,
            "/agents/0/position/2/settling_time".into(),
            !v.is_nan() && (w.is_nan() || v < w),
            "s",
        );
        m.text = format!("{} (PTSMC: {} s)", m.text, fmt(w));
        m
    };
    out.push(Claim {
        id: "4.2-rbf-faster",
        claim: "§4.2 RBF-PTSMC's z error converges faster than PTSMC's",
        paper: "faster",
        criterion: "e_z settles to 0.01 m, earlier than without the network",
        faithful: Some(z_faster(r42f)),
        robust: z_faster(r42),
    });
    let ratio = |(p, r): (&RunResult, &RunResult)| {
        let a = p.summary.agents[0].steady_max_abs_ez.unwrap_or(f64::NAN);
        let b = r.summary.agents[0].steady_max_abs_ez.unwrap_or(f64::NAN);
        let v = a / b;
        let ok = v >= 100.0 && p.summary.divergence.is_none();
        let mut m = measured(r, v, "/agents/0/steady_max_abs_ez".into(), ok, "×");
        m.source = p.source.clone();
        m.divide_by = Some((r.source.clone(), "/agents/0/steady_max_abs_ez".into()));
        m.text = format!(
            "{} (max |e_z| on [10, 20] s: {} m vs {} m)",
            m.text,
            fmt(a),
            fmt(b)
        );
        m
    };
    out.push(Claim {
        id: "4.2-z-accuracy-200x",
        claim: "§4.2 RBF-PTSMC improves the z accuracy about 200 times",
        paper: "≈ 200×",
        criterion: "ratio of steady max |e_z| (PTSMC / RBF-PTSMC) at least 100",
        faithful: Some(ratio(r42f)),
        robust: ratio(r42),
    });
    let bounded = |r: &RunResult| {
        let v = r.summary.agents[0].max_abs_weight;
        measured(
            r,
            v,
            "/agents/0/max_abs_weight".into(),
            v.is_finite() && v < 10.0,
            "",
        )
    };
    out.push(Claim {
        id: "4.2-estimate-bounded",
        claim: "§4.2 the estimate f̂_z stays bounded (it need not converge to f_z)",
        paper: "bounded",
        criterion: "max |Ŵ_j| over the run finite and below 10",
        faithful: Some(bounded(r42f.1)),
        robust: bounded(r42.1),
    });
    let over_agents = |r: &RunResult,
                       field: &str,
                       pick: &dyn Fn(&skyform::metrics::FormationMetrics) -> Vec<f64>,
                       min: bool| {
        let mut best: Option<(usize, usize, f64)> = None;
        for a in &r.summary.agents {
            if let Some(f) = &a.formation {
                for (k, v) in pick(f).into_iter().enumerate() {
                    if best.is_none_or(|b| if min { v < b.2 } else { v > b.2 }) {
                        best = Some((a.agent, k, v));
                    }
                }
            }
        }
        let (i, k, v) = best.unwrap_or((0, 0, f64::NAN));
        (
            v,
            if field.ends_with(']') {
                format!("/agents/{i}/formation/{}/{k}", field.trim_end_matches("[]"))
            } else {
                format!("/agents/{i}/formation/{field}")
            },
        )
    };
    let avoid = |r: &RunResult| {
        let (v, p) = over_agents(
            r,
            "min_planned_surface_distance[]",
            &|f| f.min_planned_surface_distance.clone(),
            true,
        );
        measured(r, v, p, v > 0.0, "m")
    };
    out.push(Claim {
        id: "4.3-obstacles-avoided",
        claim: "§4.3 the planned paths avoid the obstacles",
        paper: "avoided",
        criterion: "closest planned approach to any obstacle sphere is outside it",
        faithful: Some(avoid(p43f)),
        robust: avoid(p43),
    });
    let trap = |r: &RunResult| {
        let (v, p) = over_agents(r, "longest_stall", &|f| vec![f.longest_stall], false);
        measured(r, v, p, v < 10.0, "s")
    };
    out.push(Claim {
        id: "4.3-no-local-minimum",
        claim: "§4.3 the virtual force keeps the formation from getting stuck in a local minimum",
        paper: "not stuck",
        criterion: "longest stall of progress along the reference below 10 s (metrics.stuck_time)",
        faithful: Some(trap(p43f)),
        robust: trap(p43),
    });
    let back = |r: &RunResult| {
        let (v, p) = over_agents(
            r,
            "final_plan_offset",
            &|f| vec![f.final_plan_offset],
            false,
        );
        measured(r, v, p, v < 0.1, "m")
    };
    out.push(Claim {
        id: "4.3-return-to-reference",
        claim: "§4.3 the formation returns to its reference after the obstacles",
        paper: "returns",
        criterion: "final |ξ_d − ξ_r| below 0.1 m for every agent",
        faithful: Some(back(p43f)),
        robust: back(p43),
    });
    let lead = |r: &RunResult| {
        let (k, v) = max_after(r, 0);
        measured(
            r,
            v,
            format!("/agents/0/position/{k}/max_abs_after_bound"),
            v <= 0.05,
            "m",
        )
    };
    out.push(Claim {
        id: "4.3-leader-error-0.05",
        claim: "§4.3 the leader's tracking error stays within 0.05 m during avoidance",
        paper: "≤ 0.05 m",
        criterion: "leader max |P − ξ_d| per axis after T_c1 + T_c2",
        faithful: Some(lead(p43f)),
        robust: lead(p43),
    });
    let ft_bound = |r: &RunResult| {
        let b = r.summary.bounds.position;
        let mut m = settle(r, "position", b);
        m.text = format!("{} (bound {} s)", m.text, fmt(b));
        m
    };
    out.push(Claim {
        id: "ftsmc-within-bound",
        claim: "(skyform) FTSMC settles within its Polyakov bound computed from its gains",
        paper: "—",
        criterion: "worst position axis settles before the bound",
        faithful: Some(ft_bound(f41f)),
        robust: ft_bound(f41),
    });
    Ok(out)
}

fn yes(m: &Measured) -> &'static str {
    if m.holds {
        "yes"
    } else {
        "**no**"
    }
}

fn claims_table(claims: &[Claim]) -> String {
    let mut s = String::from("| claim | paper | faithful | robust | holds (faithful / robust) |\n|---|---|---|---|---|\n");
    for c in claims {
        let f = c.faithful.as_ref();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} / {} |",
            c.claim,
            c.paper,
            f.map_or("—".into(), |m| m.text.clone()),
            c.robust.text,
            f.map_or("—", yes),
            yes(&c.robust)
        );
    }
    s
}

fn report_md(claims: &[Claim], results: &BTreeMap<String, RunResult>, used: &[Used]) -> String {
    let mut s = String::from("# skyform paper report\n\n");
    s.push_str("Liu et al., *Adaptive Predefined-Time Sliding Mode Control for Quadrotor Formation with Obstacle and Inter-Quadrotor Avoidance*, Sensors 2023, 23, 2392 — reproduced by `skyform paper`.\n\n");
    s.push_str("*Faithful* is the paper as written (no command guard; the paper's virtual-force trigger; Γ = 1); *robust* is skyform's defaults (u_z floor of 1 m/s²; the head-on trigger; Γ = 1). Every number below is read from the `summary.json` named in `claims.json`.\n\n## Claims\n\n");
    s.push_str(&claims_table(claims));
    s.push_str("\n## Criteria\n\n");
    for c in claims {
        let _ = writeln!(s, "- {}: {}", c.claim, c.criterion);
    }
    s.push_str("\n## Runs\n\n| run | status | t_end (s) | position bound (s) | attitude bound (s) |\n|---|---|---|---|---|\n");
    for (k, r) in results {
        let _ = writeln!(
            s,
            "| {k} | {}{} | {} | {} | {} |",
            r.summary.status,
            status_note(r),
            fmt(r.summary.t_end),
            fmt(r.summary.bounds.position),
            fmt(r.summary.bounds.attitude)
        );
    }
    s.push_str("\n## Parameters\n\nEach run is a shipped scenario file (with the overrides shown); `runs/*/summary.json` lists every parameter with its default.\n\n| run | scenario | overrides |\n|---|---|---|\n");
    for (k, f, ov) in used {
        let o: Vec<String> = ov.iter().map(|(p, v)| format!("`{p} = {v}`")).collect();
        let _ = writeln!(
            s,
            "| {k} | `scenarios/{f}` | {} |",
            if o.is_empty() {
                "—".into()
            } else {
                o.join(", ")
            }
        );
    }
    s.push_str("\n## Figures\n\n");
    for (stem, title) in FIGURES {
        let _ = writeln!(s, "- [{title}]({stem}.png)");
    }
    s
}

const FIGURES: [(&str, &str); 10] = [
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

fn figures(dir: &Path, results: &BTreeMap<String, RunResult>) -> anyhow::Result<()> {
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
    let fm = &r("4.3")?.trace;
    let mut paths = Vec::new();
    for (i, a) in fm.agents.iter().enumerate() {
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
    let spheres: Vec<([f64; 3], f64)> = results
        .get("4.3")
        .map(|_| {
            vec![
                ([0.0, 80.0, 80.0], 50.0),
                ([60.0, 120.0, 120.0], 50.0),
                ([-60.0, 120.0, 120.0], 50.0),
            ]
        })
        .unwrap_or_default();
    plot::save_3d(
        dir,
        "fig09_formation_3d",
        "Fig. 9: planned and flown paths with the obstacle spheres (§4.3)",
        &paths,
        &spheres,
    )?;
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
                    series: vec![series(
                        "leader",
                        0,
                        &fm.t,
                        fm.agents[0].e.iter().map(|v| v[k]),
                    )],
                }],
            },
        )?;
    }
    Ok(())
}
