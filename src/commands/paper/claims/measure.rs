//! A number read from a run's summary, held against a claim's criterion: its value, the
//! text of its cell, the file and JSON pointer it comes from, and its margin.

use super::{Crit, Measured};
use crate::commands::paper::RunResult;
use std::fmt::Write as _;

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
pub(super) fn measured(
    r: &RunResult,
    value: f64,
    pointer: String,
    crit: Crit,
    unit: &str,
) -> Measured {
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
pub(super) fn append(m: &mut Measured, r: &RunResult, extra: String) {
    if r.summary.divergence.is_none() {
        let _ = write!(m.text, " {extra}");
    }
}

/// Worst settling time over agent 0's axes of `field` ("position" or "attitude").
pub(super) fn settle(r: &RunResult, field: &str, crit: Crit) -> Measured {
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

pub(super) fn max_after(r: &RunResult, agent: usize) -> (usize, f64) {
    r.summary.agents[agent]
        .position
        .iter()
        .map(|p| p.max_abs_after_bound)
        .enumerate()
        .fold((0, -1.0), |b, (k, v)| if v > b.1 { (k, v) } else { b })
}

#[cfg(test)]
mod tests {
    use super::fmt;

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
}
