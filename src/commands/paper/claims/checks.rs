//! The paper's claims one by one: each statement, the paper's number, the criterion, and
//! the number read from the faithful, robust and beyond runs.

use super::measure::{append, diverged_text, fmt, max_after, measured, settle};
use super::{claim, Claim, Crit};
use crate::commands::paper::RunResult;
use crate::Failure;

/// The claims, read from the runs `get` returns by id.
pub(crate) fn claims<'a>(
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
