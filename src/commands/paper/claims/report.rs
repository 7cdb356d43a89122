//! The claims as Markdown: the claims table, the sensitivity table, and `report.md`.

use super::measure::{diverged_text, fmt};
use super::{sensitivity, Claim, Measured};
use crate::commands::paper::{RunResult, Used};
use std::collections::BTreeMap;
use std::fmt::Write as _;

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
pub(crate) fn claims_table(claims: &[Claim]) -> String {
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
pub(crate) fn sensitivity_table(claims: &[Claim]) -> String {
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
pub(crate) fn report_md(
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
    for (stem, title) in crate::commands::paper::figures::FIGURES {
        // the caption under the image (the images carry none)
        let _ = writeln!(s, "![{title}]({stem}.png)\n\n*{title}*\n");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::{margin_text, short_text, Measured};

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
}
