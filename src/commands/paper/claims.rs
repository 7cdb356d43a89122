//! The paper's claims, each checked against a number read from a run's summary, with its
//! margin to the threshold, and `report.md`.

use super::sensitivity::{self, Flip};
use super::{RunResult, Used};
use crate::Failure;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// How "holds" is decided: the number against a threshold.
#[derive(Debug, Clone, Copy)]
enum Crit {
    /// value < threshold
    Below(f64),
    /// value ≤ threshold
    AtMost(f64),
    /// value > threshold
    Above(f64),
    /// value ≥ threshold
    AtLeast(f64),
}

impl Crit {
    fn holds(self, v: f64) -> bool {
        match self {
            Crit::Below(t) => v < t,
            Crit::AtMost(t) => v <= t,
            Crit::Above(t) => v > t,
            Crit::AtLeast(t) => v >= t,
        }
    }
    fn threshold(self) -> f64 {
        match self {
            Crit::Below(t) | Crit::AtMost(t) | Crit::Above(t) | Crit::AtLeast(t) => t,
        }
    }
    /// Signed distance from the threshold, positive on the side where the claim holds.
    fn margin(self, v: f64) -> f64 {
        match self {
            Crit::Below(t) | Crit::AtMost(t) => t - v,
            Crit::Above(t) | Crit::AtLeast(t) => v - t,
        }
    }
}

/// One measured number and where it comes from.
#[derive(Debug, Clone, Serialize)]
pub struct Measured {
    /// The number (null when the run never reached it, e.g. an unsettled error).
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
    /// The threshold the number is held against (null when there is none to cross, e.g. the
    /// other controller never settles).
    pub threshold: Option<f64>,
    /// How far the number is from the threshold, in its unit, positive on the side where the
    /// claim holds (null when either is missing or the run diverged).
    pub margin: Option<f64>,
    /// `margin` divided by the threshold's magnitude.
    pub margin_relative: Option<f64>,
}

/// Verdicts per setup: "yes", "no", "depends on …" (see `sensitivity`), or null.
#[derive(Debug, Clone, Serialize)]
pub struct Verdicts {
    /// The paper as written.
    pub faithful: Option<String>,
    /// skyform's defaults.
    pub robust: String,
    /// skyform's own setup.
    pub beyond: Option<String>,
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
    /// The verdicts, with the sensitivity to our choices folded in.
    pub verdict: Verdicts,
    /// The robust and beyond verdicts with each [choice] of ours changed in turn.
    pub sensitivity: Vec<Flip>,
}

/// A number with four significant digits (scientific outside [1e-3, 1e5)); NaN, the time
/// of an event that never came, prints as "never".
pub(crate) fn fmt(v: f64) -> String {
    if v.is_nan() {
        "never".into()
    } else {
        crate::report::significant(v, 4)
    }
}

/// "diverged at t = … s (quantity = value)", the whole text of a diverged run's cell.
pub(crate) fn diverged_text(r: &RunResult) -> Option<String> {
    r.summary.divergence.as_ref().map(|d| {
        format!(
            "diverged at t = {} s ({} = {})",
            fmt(d.t),
            d.quantity,
            fmt(d.value)
        )
    })
}

/// A measured number against its criterion. A run that diverged, deadlocked or was
/// captured (`RunSummary::avoidance_failure`) fails every claim read from it, whatever the
/// number says.
fn measured(r: &RunResult, value: f64, pointer: String, crit: Crit, unit: &str) -> Measured {
    let diverged = diverged_text(r);
    let failure = r.summary.avoidance_failure();
    let ok = crit.holds(value) && diverged.is_none() && failure.is_none();
    let t = crit.threshold();
    let margin = crit.margin(value);
    let finite = |x: f64| x.is_finite().then_some(x);
    let margin = if diverged.is_none() {
        finite(margin)
    } else {
        None
    };
    Measured {
        value,
        holds: ok,
        text: match (diverged, failure) {
            (Some(d), _) => d,
            (None, f) => {
                let v = if value.is_nan() || unit.is_empty() {
                    fmt(value)
                } else {
                    format!("{} {unit}", fmt(value))
                };
                match f {
                    Some(f) => format!("{v}, but {f}"),
                    None => v,
                }
            }
        },
        source: r.source.clone(),
        pointer,
        divide_by: None,
        threshold: finite(t),
        margin,
        margin_relative: margin.and_then(|m| finite(m / t.abs())),
    }
}

/// Appends a comparison to a measured text, unless the run diverged (its cell says only that).
fn append(m: &mut Measured, r: &RunResult, extra: String) {
    if r.summary.divergence.is_none() {
        let _ = write!(m.text, " {extra}");
    }
}

/// Worst settling time over agent 0's axes of `field` ("position" or "attitude").
fn settle(r: &RunResult, field: &str, crit: Crit) -> Measured {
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
        crit,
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

/// A claim with its verdicts from the measured numbers alone (sensitivity added later).
fn claim(
    id: &'static str,
    claim: &'static str,
    paper: &'static str,
    criterion: &'static str,
    faithful: Option<Measured>,
    robust: Measured,
    beyond: Option<Measured>,
) -> Claim {
    let word = |m: &Measured| if m.holds { "yes" } else { "no" }.to_string();
    Claim {
        id,
        claim,
        paper,
        criterion,
        verdict: Verdicts {
            faithful: faithful.as_ref().map(word),
            robust: word(&robust),
            beyond: beyond.as_ref().map(word),
        },
        faithful,
        robust,
        beyond,
        sensitivity: Vec::new(),
    }
}

/// The claims, read from the runs `get` returns by id.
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
    let mut out = Vec::new();
    out.push(claim(
        "4.1-position-2s",
        "§4.1 PTSMC position error converges within 2 s (bound T_c1 + T_c2 = 5.5 s)",
        "< 2 s",
        "worst axis settles to the position tolerance (0.01 m) before 2 s",
        Some(settle(p41f, "position", Crit::Below(2.0))),
        settle(p41, "position", Crit::Below(2.0)),
        None,
    ));
    let faster = |p: &RunResult, f: &RunResult| {
        let other = settle(f, "position", Crit::Below(f64::INFINITY));
        let limit = if other.value.is_nan() {
            f64::INFINITY
        } else {
            other.value
        };
        let mut m = settle(p, "position", Crit::Below(limit));
        m.holds = m.holds && other.holds;
        append(&mut m, p, format!("vs FTSMC {}", other.text));
        m
    };
    out.push(claim(
        "4.1-faster-than-ftsmc",
        "§4.1 PTSMC converges faster than FTSMC",
        "faster",
        "PTSMC's worst position settling time is below FTSMC's",
        Some(faster(p41f, f41f)),
        faster(p41, f41),
        None,
    ));
    let smaller = |p: &RunResult, f: &RunResult| {
        let (k, v) = max_after(p, 0);
        let (_, w) = max_after(f, 0);
        let w = if f.summary.divergence.is_some() {
            f64::NAN
        } else {
            w
        };
        let mut m = measured(
            p,
            v,
            format!("/agents/0/position/{k}/max_abs_after_bound"),
            Crit::Below(w),
            "m",
        );
        append(&mut m, p, format!("vs FTSMC {} m", fmt(w)));
        m
    };
    out.push(claim(
        "4.1-steady-error-vs-ftsmc",
        "§4.1 PTSMC's steady position error is smaller than FTSMC's",
        "smaller",
        "max |e| over the axes after 5.5 s is below FTSMC's",
        Some(smaller(p41f, f41f)),
        smaller(p41, f41),
        None,
    ));
    out.push(claim(
        "4.1-attitude-1s",
        "§4.1 attitude error converges within 1 s (bound T_c3 + T_c4 = 1.5 s)",
        "< 1 s",
        "worst axis of A − x_f (filtered reference) settles to the attitude tolerance (0.01 rad) before 1 s",
        Some(settle(p41f, "attitude", Crit::Below(1.0))),
        settle(p41, "attitude", Crit::Below(1.0)),
        None,
    ));
    let smooth = |r: &RunResult| {
        let v = r.summary.agents[0].peak_thrust_after_1s;
        let hover = r.hover_thrust;
        let mut m = measured(
            r,
            v,
            "/agents/0/peak_thrust_after_1s".into(),
            Crit::Below(1.5 * hover),
            "N",
        );
        append(&mut m, r, format!("(hover {} N)", fmt(hover)));
        m
    };
    out.push(claim(
        "4.1-smooth-lift",
        "§4.1 the lift curve is smooth, without frequent shaking",
        "smooth",
        "peak thrust after 1 s below 1.5 × hover thrust (16.2 N)",
        Some(smooth(p41f)),
        smooth(p41),
        None,
    ));
    let chatter = |r: &RunResult| {
        let v = r.summary.agents[0].peak_tau_after_bound;
        measured(
            r,
            v,
            "/agents/0/peak_tau_after_bound".into(),
            Crit::Below(10.0),
            "rad/s²",
        )
    };
    out.push(claim(
        "4.1-small-torque-chattering",
        "§4.1 the torque shows only a small amount of shaking",
        "small",
        "peak |τ| after 1.5 s below 10 rad/s² (tracking the helix needs < 1)",
        Some(chatter(p41f)),
        chatter(p41),
        None,
    ));
    let z_faster = |(p, r): (&RunResult, &RunResult)| {
        let settling = |x: &RunResult| {
            x.summary.agents[0].position[2]
                .settling_time
                .unwrap_or(f64::NAN)
        };
        let (v, w) = (settling(r), settling(p));
        let mut m = measured(
            r,
            v,
            "/agents/0/position/2/settling_time".into(),
            Crit::Below(if w.is_nan() { f64::INFINITY } else { w }),
            "s",
        );
        let w_text = match diverged_text(p) {
            Some(d) => d,
            None if w.is_nan() => "never".into(),
            None => format!("{} s", fmt(w)),
        };
        append(&mut m, r, format!("vs PTSMC {w_text}"));
        m
    };
    out.push(claim(
        "4.2-rbf-faster",
        "§4.2 RBF-PTSMC's z error converges faster than PTSMC's",
        "faster",
        "e_z settles to the position tolerance (0.01 m), earlier than without the network",
        Some(z_faster(r42f)),
        z_faster(r42),
        None,
    ));
    let ratio = |(p, r): (&RunResult, &RunResult)| {
        let a = p.summary.agents[0].steady_max_abs_ez.unwrap_or(f64::NAN);
        let b = r.summary.agents[0].steady_max_abs_ez.unwrap_or(f64::NAN);
        let both = if p.summary.divergence.is_some() { p } else { r };
        let mut m = measured(
            both,
            a / b,
            "/agents/0/steady_max_abs_ez".into(),
            Crit::AtLeast(100.0),
            "×",
        );
        m.source = p.source.clone();
        m.divide_by = Some((r.source.clone(), "/agents/0/steady_max_abs_ez".into()));
        append(
            &mut m,
            both,
            format!("(max |e_z| on [10, 20] s: {} m vs {} m)", fmt(a), fmt(b)),
        );
        m
    };
    out.push(claim(
        "4.2-z-accuracy-200x",
        "§4.2 RBF-PTSMC improves the z accuracy about 200 times",
        "≈ 200×",
        "ratio of steady max |e_z| (PTSMC / RBF-PTSMC) at least 100",
        Some(ratio(r42f)),
        ratio(r42),
        None,
    ));
    let bounded = |r: &RunResult| {
        let v = r.summary.agents[0].max_abs_weight;
        measured(
            r,
            v,
            "/agents/0/max_abs_weight".into(),
            Crit::Below(10.0),
            "",
        )
    };
    out.push(claim(
        "4.2-estimate-bounded",
        "§4.2 the estimate f̂_z stays bounded (it need not converge to f_z)",
        "bounded",
        "max |Ŵ_j| over the run finite and below 10",
        Some(bounded(r42f.1)),
        bounded(r42.1),
        None,
    ));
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
        measured(r, v, p, Crit::Above(0.0), "m")
    };
    out.push(claim(
        "4.3-obstacles-avoided",
        "§4.3 the planned paths avoid the obstacles",
        "avoided",
        "closest planned approach to any obstacle sphere is outside it",
        Some(avoid(p43f)),
        avoid(p43),
        Some(avoid(p43d)),
    ));
    let trap = |r: &RunResult| {
        let (v, p) = over_agents(r, "longest_stall", &|f| vec![f.longest_stall], false);
        measured(r, v, p, Crit::Below(10.0), "s")
    };
    out.push(claim(
        "4.3-no-local-minimum",
        "§4.3 the virtual force keeps the formation from getting stuck in a local minimum",
        "not stuck",
        "longest stall of progress along the reference below 10 s (metrics.stuck_time)",
        Some(trap(p43f)),
        trap(p43),
        Some(trap(p43d)),
    ));
    let back = |r: &RunResult| {
        let (v, p) = over_agents(
            r,
            "final_plan_offset",
            &|f| vec![f.final_plan_offset],
            false,
        );
        measured(r, v, p, Crit::Below(0.1), "m")
    };
    out.push(claim(
        "4.3-return-to-reference",
        "§4.3 the formation returns to its reference after the obstacles",
        "returns",
        "final |ξ_d − ξ_r| below 0.1 m for every agent",
        Some(back(p43f)),
        back(p43),
        Some(back(p43d)),
    ));
    let lead = |r: &RunResult| {
        let (k, v) = max_after(r, 0);
        measured(
            r,
            v,
            format!("/agents/0/position/{k}/max_abs_after_bound"),
            Crit::AtMost(0.05),
            "m",
        )
    };
    out.push(claim(
        "4.3-leader-error-0.05",
        "§4.3 the leader's tracking error stays within 0.05 m during avoidance",
        "≤ 0.05 m",
        "leader max |P − ξ_d| per axis after T_c1 + T_c2",
        Some(lead(p43f)),
        lead(p43),
        Some(lead(p43d)),
    ));
    let ft_bound = |r: &RunResult| {
        let b = r.summary.bounds.position;
        let mut m = settle(r, "position", Crit::Below(b));
        append(&mut m, r, format!("(bound {} s)", fmt(b)));
        m
    };
    out.push(claim(
        "ftsmc-within-bound",
        "(skyform) FTSMC settles within its Polyakov bound computed from its gains",
        "—",
        "worst position axis settles before the bound",
        Some(ft_bound(f41f)),
        ft_bound(f41),
        None,
    ));
    Ok(out)
}

/// Folds the claims computed under each alternative (`alternatives[j]` under
/// `sensitivity::ALTERNATIVES[j]`) into the base claims: sensitivity rows and verdicts.
pub(super) fn add_sensitivity(claims: &mut [Claim], alternatives: &[Vec<Claim>]) {
    for (k, c) in claims.iter_mut().enumerate() {
        c.sensitivity = sensitivity::flips(k, alternatives);
        let robust: Vec<(bool, &'static str)> = c
            .sensitivity
            .iter()
            .zip(sensitivity::choices())
            .map(|(f, ch)| (f.robust.holds, ch))
            .collect();
        c.verdict.robust = sensitivity::verdict(c.robust.holds, &robust);
        if let Some(b) = &c.beyond {
            let beyond: Vec<(bool, &'static str)> = c
                .sensitivity
                .iter()
                .zip(sensitivity::choices())
                .filter_map(|(f, ch)| f.beyond.as_ref().map(|o| (o.holds, ch)))
                .collect();
            c.verdict.beyond = Some(sensitivity::verdict(b.holds, &beyond));
        }
    }
}

/// The margin to the threshold; where it is positive but the claim fails anyway (a
/// deadlock, a capture) the cell says why, and where the value is negligible next to the
/// threshold (the margin prints as the threshold itself) it says so.
fn margin_text(m: &Measured) -> String {
    let (Some(x), Some(t)) = (m.margin, m.threshold) else {
        return "—".into();
    };
    let mut s = format!("{} (threshold {}", fmt(x), fmt(t));
    if fmt(x) == fmt(t) && m.value != 0.0 {
        let _ = write!(s, "; the value {} is ≈ 0 next to it", fmt(m.value));
    }
    if x >= 0.0 && !m.holds {
        let why = m
            .text
            .split_once(", but ")
            .map_or("the run failed", |(_, w)| w);
        let _ = write!(s, "; no, though: {why}");
    }
    s.push(')');
    s
}

/// A faithful cell: a diverged run's cell is only "diverged at t = … s"; its quantity is
/// in the Runs table (one long sentence repeated in every row says nothing new).
fn short_text(m: &Measured) -> String {
    match m.text.strip_prefix("diverged at t = ") {
        Some(rest) => format!(
            "diverged at t = {} (see Runs)",
            rest.split_once(" (").map_or(rest, |(t, _)| t)
        ),
        None => m.text.clone(),
    }
}

fn bold_unless_yes(v: &str) -> String {
    if v == "yes" {
        v.into()
    } else {
        format!("**{v}**")
    }
}

/// The claims table (report.md, the console and docs/results.md).
pub(super) fn claims_table(claims: &[Claim]) -> String {
    let mut s = String::from("| claim (paper) | paper | faithful | robust | beyond (skyform) | robust margin | verdict (faithful / robust / beyond) |\n|---|---|---|---|---|---|---|\n");
    for c in claims {
        let (f, b) = (c.faithful.as_ref(), c.beyond.as_ref());
        let v = &c.verdict;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} / {} / {} |",
            esc(c.claim),
            esc(c.paper),
            f.map_or("—".into(), |m| esc(&short_text(m))),
            esc(&c.robust.text),
            b.map_or("—".into(), |m| esc(&m.text)),
            margin_text(&c.robust),
            v.faithful.as_deref().map_or("—".into(), bold_unless_yes),
            bold_unless_yes(&v.robust),
            v.beyond.as_deref().map_or("—".into(), bold_unless_yes),
        );
    }
    s
}

/// A table cell: pipes escaped.
fn esc(text: &str) -> String {
    text.replace('|', "\\|")
}

/// The sensitivity table: each claim's robust verdict (and beyond, where it has one) under
/// each alternative.
pub(super) fn sensitivity_table(claims: &[Claim]) -> String {
    let mut s = String::from("| claim | ours |");
    let mut rule = String::from("|---|---|");
    for a in sensitivity::ALTERNATIVES {
        let _ = write!(
            s,
            " {} |",
            a.setting.split(" (").next().unwrap_or(a.setting)
        );
        rule.push_str("---|");
    }
    let _ = writeln!(s, "\n{rule}");
    let cell =
        |holds: bool, text: &str| format!("{} {}", if holds { "yes" } else { "no" }, esc(text));
    for c in claims {
        let _ = write!(s, "| {} | {} |", c.id, cell(c.robust.holds, &c.robust.text));
        for f in &c.sensitivity {
            let _ = write!(s, " {} |", cell(f.robust.holds, &f.robust.text));
        }
        s.push('\n');
        if let Some(b) = &c.beyond {
            let _ = write!(s, "| {} (beyond) | {} |", c.id, cell(b.holds, &b.text));
            for f in &c.sensitivity {
                let o = f.beyond.as_ref();
                let _ = write!(s, " {} |", o.map_or("—".into(), |o| cell(o.holds, &o.text)));
            }
            s.push('\n');
        }
    }
    s
}

/// `report.md`.
pub(super) fn report_md(
    claims: &[Claim],
    results: &BTreeMap<String, &RunResult>,
    used: &[Used],
) -> String {
    let mut s = String::from("# skyform paper report\n\n");
    let _ = writeln!(
        s,
        "skyform {}, commit {} ({}). Liu et al., *Adaptive Predefined-Time Sliding Mode Control for Quadrotor Formation with Obstacle and Inter-Quadrotor Avoidance*, Sensors 2023, 23, 2392 — reproduced by `skyform paper`.\n",
        env!("CARGO_PKG_VERSION"),
        env!("SKYFORM_COMMIT"),
        env!("SKYFORM_COMMIT_DATE"),
    );
    s.push_str("*Faithful* is the paper as written (no command guard; the paper's virtual-force trigger; Γ = 1); *robust* is skyform's defaults (u_z floor of 1 m/s²; Γ = 1) with the `head-on` trigger rule (docs/model.md §3.8; the paper's runs name their rule); *beyond* is a setup of skyform's own where the robust one fails a claim (§4.3: the `detour` virtual force with a 5 m attraction limit, `scenarios/paper-4.3-detour.toml`; not the paper's method). Every number below is read from the `summary.json` named in `claims.json`. The margin is the distance from the claim's threshold, positive where the claim holds. A verdict that changes when one of our [choice]s is changed (see Sensitivity) reads \"depends on …\".\n\n## Claims\n\n");
    s.push_str(&claims_table(claims));
    s.push_str("\n## Criteria\n\n");
    for c in claims {
        let _ = writeln!(s, "- {}: {}", c.claim, c.criterion);
    }
    s.push_str("\n## Sensitivity\n\nEach [choice] of ours that could flip a verdict, changed one at a time in the robust and beyond runs (`runs/sensitivity/<alternative>/`); \"yes\"/\"no\" is the verdict under that alternative. An alternative a run does not have (ε_N of FTSMC, υ without an estimator) leaves that run as it is.\n\n");
    s.push_str(&sensitivity_table(claims));
    s.push_str("\n## Runs\n\nA diverged run stops at the step whose state is first outside `simulation.limits` (its t is the divergence time); t_end is the last step inside them.\n\n| run | status | t_end (s) | position bound (s) | attitude bound (s) |\n|---|---|---|---|---|\n");
    for (k, r) in results {
        let _ = writeln!(
            s,
            "| {k} | {} | {} | {} | {} |",
            diverged_text(r).unwrap_or_else(|| r.summary.status.to_string()),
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
        // the caption under the image (the images carry none)
        let _ = writeln!(s, "![{title}]({stem}.png)\n\n*{title}*\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{fmt, margin_text, short_text, Crit, Measured};

    fn measured(value: f64, holds: bool, text: &str, threshold: f64, margin: f64) -> Measured {
        Measured {
            value,
            holds,
            text: text.into(),
            source: String::new(),
            pointer: String::new(),
            divide_by: None,
            threshold: Some(threshold),
            margin: Some(margin),
            margin_relative: None,
        }
    }

    #[test]
    fn a_positive_margin_with_a_no_says_why_and_a_negligible_value_says_so() {
        // §4.3 "avoid the obstacles": 0.8069 m clear, but the formation deadlocked
        let m = measured(
            0.8069,
            false,
            "0.8069 m, but deadlock (3 agents stuck)",
            0.0,
            0.8069,
        );
        assert_eq!(
            margin_text(&m),
            "0.8069 (threshold 0; no, though: deadlock (3 agents stuck))"
        );
        // §4.3 "returns to reference": 2.71e-11 m against 0.1 m
        let m = measured(2.71e-11, true, "2.71e-11 m", 0.1, 0.1 - 2.71e-11);
        assert_eq!(
            margin_text(&m),
            "0.1 (threshold 0.1; the value 2.71e-11 is ≈ 0 next to it)"
        );
        let m = measured(1.512, true, "1.512 s", 2.0, 0.488);
        assert_eq!(margin_text(&m), "0.488 (threshold 2)");
    }

    #[test]
    fn a_diverged_cell_is_short() {
        let m = measured(
            f64::NAN,
            false,
            "diverged at t = 0.073 s (tilt max(abs(roll), abs(pitch)) (deg) = 91.23)",
            2.0,
            0.0,
        );
        assert_eq!(short_text(&m), "diverged at t = 0.073 s (see Runs)");
        let m = measured(1.5, true, "1.5 s", 2.0, 0.5);
        assert_eq!(short_text(&m), "1.5 s");
    }

    #[test]
    fn numbers_have_four_significant_digits_and_no_negative_zero() {
        assert_eq!(fmt(1.5116), "1.512");
        assert_eq!(fmt(0.0065123), "0.006512");
        assert_eq!(fmt(529.31), "529.3");
        assert_eq!(fmt(13.3), "13.3");
        assert_eq!(fmt(2.0), "2");
        assert_eq!(fmt(0.073), "0.073");
        assert_eq!(fmt(2.7e-11), "2.7e-11");
        assert_eq!(fmt(-0.00001), "-1e-5");
        assert_eq!(fmt(1234567.0), "1.23e6");
        assert_eq!(fmt(-0.0), "0");
        assert_eq!(fmt(f64::NAN), "never");
    }

    #[test]
    fn margins_are_positive_where_the_claim_holds() {
        assert_eq!(Crit::Below(2.0).margin(1.5), 0.5);
        assert!(Crit::Below(2.0).holds(1.5) && !Crit::Below(2.0).holds(2.0));
        assert!(Crit::AtMost(0.05).holds(0.05));
        assert_eq!(Crit::AtLeast(100.0).margin(1.61), 1.61 - 100.0);
        assert!(!Crit::AtLeast(100.0).holds(f64::NAN));
        assert!(!Crit::Below(2.0).holds(f64::NAN));
    }
}
