//! How much a verdict owes to a choice of ours: every \[choice\] that could flip a claim,
//! changed one at a time in the robust and beyond setups, and each claim checked again.
//! A claim whose verdict changes is reported as "depends on …", not as a plain yes or no.

use super::claims::Claim;
use serde::Serialize;
use skyform::control::{FilterStart, PositionLaw};
use skyform::scenario::{EstimatorFile, ScenarioFile};

/// One alternative to a \[choice\] of ours.
pub(super) struct Alternative {
    /// Folder name under `runs/sensitivity/` and key in `claims.json`.
    pub id: &'static str,
    /// What changes, as scenario settings.
    pub setting: &'static str,
    /// The choice it varies, for "depends on …".
    pub choice: &'static str,
    /// Applies the alternative; `false` when the run has no such choice (an FTSMC run has
    /// no ε_N, a run without an estimator no υ): its verdict is then the base run's.
    pub apply: fn(&mut ScenarioFile) -> bool,
}

fn epsilon_n_zero(f: &mut ScenarioFile) -> bool {
    match &mut f.controller.position {
        PositionLaw::Ptsmc(g) => {
            g.epsilon_n = 0.0;
            true
        }
        PositionLaw::Ftsmc(_)
        | PositionLaw::Se3(_)
        | PositionLaw::Skyform(_)
        | PositionLaw::Px4(_) => false,
    }
}

fn filter_start_command(f: &mut ScenarioFile) -> bool {
    f.controller.filter.start = FilterStart::Command;
    true
}

fn omega(f: &mut ScenarioFile, w: f64) -> bool {
    f.controller.filter.omega = w;
    true
}

/// Errata 5: with the two factors ½ of Young's inequality carried through, υ of eq 35 is
/// twice the paper's, and so is the leakage α₂υ.
fn upsilon_doubled(f: &mut ScenarioFile) -> bool {
    let leak = f
        .world_setup()
        .controller
        .estimator
        .as_ref()
        .map(|n| n.leakage());
    match (&mut f.controller.estimator, leak) {
        (Some(EstimatorFile::Rbf(r)), Some(l)) if r.leakage.is_none() => {
            r.leakage = Some(2.0 * l);
            true
        }
        _ => false,
    }
}

fn tolerance_doubled(f: &mut ScenarioFile) -> bool {
    f.metrics.position_tol = 0.02;
    f.metrics.attitude_tol = 0.02;
    true
}

/// Every \[choice\] that could flip a verdict, with the alternative tried.
pub(super) const ALTERNATIVES: &[Alternative] = &[
    Alternative {
        id: "epsilon_n-0",
        setting: "controller.position.epsilon_n = 0 (ours: 0.2)",
        choice: "ε_N",
        apply: epsilon_n_zero,
    },
    Alternative {
        id: "filter-start-command",
        setting: "controller.filter.start = \"command\" (ours: \"attitude\")",
        choice: "the command filter's start",
        apply: filter_start_command,
    },
    Alternative {
        id: "omega-30",
        setting: "controller.filter.omega = 30 (ours: 40)",
        choice: "ω_f",
        apply: |f| omega(f, 30.0),
    },
    Alternative {
        id: "omega-60",
        setting: "controller.filter.omega = 60 (ours: 40)",
        choice: "ω_f",
        apply: |f| omega(f, 60.0),
    },
    Alternative {
        id: "upsilon-2x",
        setting: "controller.estimator.leakage = 2 α₂υ (errata 5; ours: the paper's α₂υ)",
        choice: "υ vs 2υ",
        apply: upsilon_doubled,
    },
    Alternative {
        id: "tolerance-0.02",
        setting: "metrics.position_tol = metrics.attitude_tol = 0.02 (ours: 0.01)",
        choice: "the settling tolerance",
        apply: tolerance_doubled,
    },
];

/// The runs whose verdicts are re-checked (the robust and beyond columns).
pub(super) const RUNS: &[&str] = &["4.1-ptsmc", "4.1-ftsmc", "4.2", "4.3", "4.3-detour"];

/// One claim's verdict under one alternative.
#[derive(Debug, Clone, Serialize)]
pub struct Flip {
    /// Alternative id.
    pub alternative: &'static str,
    /// What was changed.
    pub setting: &'static str,
    /// The robust setup's number and verdict with it.
    pub robust: Outcome,
    /// The beyond setup's, where the claim has one.
    pub beyond: Option<Outcome>,
}

/// A number and its verdict under an alternative.
#[derive(Debug, Clone, Serialize)]
pub struct Outcome {
    /// The number (NaN serialised as null).
    pub value: Option<f64>,
    /// The claim holds.
    pub holds: bool,
    /// Report text.
    pub text: String,
}

impl Outcome {
    fn of(m: &super::claims::Measured) -> Self {
        Self {
            value: m.value.is_finite().then_some(m.value),
            holds: m.holds,
            text: m.text.clone(),
        }
    }
}

/// The sensitivity rows of claim `k` (`alternatives[j]` is the claim list computed under
/// `ALTERNATIVES[j]`).
pub(super) fn flips(k: usize, alternatives: &[Vec<Claim>]) -> Vec<Flip> {
    ALTERNATIVES
        .iter()
        .zip(alternatives)
        .map(|(a, claims)| Flip {
            alternative: a.id,
            setting: a.setting,
            robust: Outcome::of(&claims[k].robust),
            beyond: claims[k].beyond.as_ref().map(Outcome::of),
        })
        .collect()
}

/// "yes", "no", or "depends on …" (the choices under which the verdict differs).
pub(super) fn verdict(base: bool, outcomes: &[(bool, &'static str)]) -> String {
    let mut flipped: Vec<&str> = Vec::new();
    for (holds, choice) in outcomes {
        if *holds != base && !flipped.contains(choice) {
            flipped.push(choice);
        }
    }
    match (flipped.is_empty(), base) {
        (true, true) => "yes".into(),
        (true, false) => "no".into(),
        (false, b) => format!(
            "depends on {} ({} with ours)",
            flipped.join(", "),
            if b { "yes" } else { "no" }
        ),
    }
}

/// The choice each alternative varies, in order.
pub(super) fn choices() -> impl Iterator<Item = &'static str> {
    ALTERNATIVES.iter().map(|a| a.choice)
}

#[cfg(test)]
mod tests {
    use super::verdict;

    #[test]
    fn a_verdict_that_flips_names_each_choice_once() {
        assert_eq!(verdict(true, &[(true, "a"), (true, "b")]), "yes");
        assert_eq!(verdict(false, &[(false, "a")]), "no");
        assert_eq!(
            verdict(false, &[(true, "ε_N"), (false, "ω_f"), (true, "ε_N")]),
            "depends on ε_N (no with ours)"
        );
        assert_eq!(
            verdict(true, &[(false, "ω_f"), (false, "tol")]),
            "depends on ω_f, tol (yes with ours)"
        );
    }
}
