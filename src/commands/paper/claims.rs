//! The paper's claims, each checked against a number read from a run's summary, and
//! `report.md`.

use super::{RunResult, Used};
use crate::Failure;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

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
    /// skyform beyond the paper, where it has a setup of its own (§4.3: the `detour`
    /// virtual force with a 5 m attraction limit, `scenarios/paper-4.3-detour.toml`).
    pub beyond: Option<Measured>,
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
        text: match value.is_nan() || unit.is_empty() {
            true => format!("{}{}", fmt(value), status_note(r)),
            false => format!("{} {unit}{}", fmt(value), status_note(r)),
        },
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

pub(super) fn claims<'a>(
    get: &dyn Fn(&str) -> Result<&'a RunResult, Failure>,
) -> Result<Vec<Claim>, Failure> {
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
    let (p43, p43f, p43d) = (get("4.3")?, get("4.3-faithful")?, get("4.3-detour")?);
    let hover = |r: &RunResult| r.summary.agents[0].peak_thrust_after_1s;
    let mut out = Vec::new();
    out.push(Claim {
        id: "4.1-position-2s",
        claim: "§4.1 PTSMC position error converges within 2 s (bound T_c1 + T_c2 = 5.5 s)",
        paper: "< 2 s",
        criterion: "worst axis settles to 0.01 m before 2 s",
        faithful: Some(settle(p41f, "position", 2.0)),
        robust: settle(p41, "position", 2.0),
        beyond: None,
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
        beyond: None,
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
        beyond: None,
    });
    out.push(Claim {
        id: "4.1-attitude-1s",
        claim: "§4.1 attitude error converges within 1 s (bound T_c3 + T_c4 = 1.5 s)",
        paper: "< 1 s",
        criterion: "worst axis of A − x_f (filtered reference) settles to 0.01 rad before 1 s",
        faithful: Some(settle(p41f, "attitude", 1.0)),
        robust: settle(p41, "attitude", 1.0),
        beyond: None,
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
        beyond: None,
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
        beyond: None,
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
        let w_text = if w.is_nan() {
            fmt(w)
        } else {
            format!("{} s", fmt(w))
        };
        m.text = format!("{} (PTSMC: {w_text})", m.text);
        m
    };
    out.push(Claim {
        id: "4.2-rbf-faster",
        claim: "§4.2 RBF-PTSMC's z error converges faster than PTSMC's",
        paper: "faster",
        criterion: "e_z settles to 0.01 m, earlier than without the network",
        faithful: Some(z_faster(r42f)),
        robust: z_faster(r42),
        beyond: None,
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
            "{} (max abs(e_z) on [10, 20] s: {} m vs {} m)",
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
        beyond: None,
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
        beyond: None,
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
        beyond: Some(avoid(p43d)),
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
        beyond: Some(trap(p43d)),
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
        beyond: Some(back(p43d)),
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
        beyond: Some(lead(p43d)),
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
        beyond: None,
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

pub(super) fn claims_table(claims: &[Claim]) -> String {
    let mut s = String::from("| claim | paper | faithful | robust | beyond (skyform) | holds (faithful / robust / beyond) |\n|---|---|---|---|---|---|\n");
    for c in claims {
        let (f, b) = (c.faithful.as_ref(), c.beyond.as_ref());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} / {} / {} |",
            c.claim,
            c.paper,
            f.map_or("—".into(), |m| m.text.clone()),
            c.robust.text,
            b.map_or("—".into(), |m| m.text.clone()),
            f.map_or("—", yes),
            yes(&c.robust),
            b.map_or("—", yes)
        );
    }
    s
}

pub(super) fn report_md(
    claims: &[Claim],
    results: &BTreeMap<String, RunResult>,
    used: &[Used],
) -> String {
    let mut s = String::from("# skyform paper report\n\n");
    s.push_str("Liu et al., *Adaptive Predefined-Time Sliding Mode Control for Quadrotor Formation with Obstacle and Inter-Quadrotor Avoidance*, Sensors 2023, 23, 2392 — reproduced by `skyform paper`.\n\n");
    s.push_str("*Faithful* is the paper as written (no command guard; the paper's virtual-force trigger; Γ = 1); *robust* is skyform's defaults (u_z floor of 1 m/s²; the head-on trigger; Γ = 1); *beyond* is a setup of skyform's own where the robust one fails a claim (§4.3: the `detour` virtual force with a 5 m attraction limit, `scenarios/paper-4.3-detour.toml`; not the paper's method). Every number below is read from the `summary.json` named in `claims.json`.\n\n## Claims\n\n");
    s.push_str(&claims_table(claims));
    s.push_str("\n## Criteria\n\n");
    for c in claims {
        let _ = writeln!(s, "- {}: {}", c.claim, c.criterion);
    }
    s.push_str("\n## Runs\n\n| run | status | t_end (s) | position bound (s) | attitude bound (s) |\n|---|---|---|---|---|\n");
    for (k, r) in results {
        let _ = writeln!(
            s,
            "| {k} | {} | {} | {} | {} |",
            match &r.summary.divergence {
                Some(d) => format!("diverged at t = {:.3} s: {}", d.t, d.quantity),
                None => r.summary.status.to_string(),
            },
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
    for (stem, title) in super::figures::FIGURES {
        let _ = writeln!(s, "- [{title}]({stem}.png)");
    }
    s
}
