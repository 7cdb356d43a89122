//! The paper's claims, each checked against a number read from a run's summary, with its
//! margin to the threshold: a claim, its measured numbers and its verdicts, with the
//! sensitivity to skyform's choices folded in.

mod checks;
mod measure;
mod report;

pub(super) use checks::claims;
pub(crate) use measure::fmt;
pub(super) use report::{claims_table, report_md, sensitivity_table};

use super::sensitivity::{self, Flip};
use serde::Serialize;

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
    /// The robust and beyond verdicts with each \[choice\] of ours changed in turn.
    pub sensitivity: Vec<Flip>,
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

#[cfg(test)]
mod tests {
    use super::Crit;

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
