//! The outcome class of a run or a Monte Carlo sample (skyform's, beyond the paper):
//! `completed`, `lost`, `crashed` or `diverged`. A run that stopped at a divergence is
//! `diverged`; one in which an agent crashed (`[collisions]` `on_contact = "crash"`) is
//! `crashed` (ours); otherwise a run that ran to its end is `lost` when one agent's
//! plan-to-vehicle distance ‖P − ξ_d‖ after the position bound exceeds
//! `metrics.lost_distance` (default 1 m) — or, if the run ends before the bound, when the
//! last distance does (it never came back) — else `completed`. The [`Miss`] accumulator
//! measures that distance step by step.

use crate::math::Vec3;
use serde::Serialize;

/// How a run ended, as `summary.json` `status`, `samples.csv` `status` and the tables
/// count it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum RunOutcome {
    /// Ran to the end, every agent within `metrics.lost_distance` of its plan after the
    /// bound.
    Completed,
    /// Ran to the end, but an agent was farther than `metrics.lost_distance` from its plan
    /// after the bound.
    Lost,
    /// An agent crashed (`[collisions]` `on_contact = "crash"`; ours): it left the world,
    /// the others flew on. A crash outranks lost (a crashed agent's plan distance means
    /// nothing); a divergence outranks a crash.
    Crashed,
    /// Stopped at a non-finite or runaway state (the simulator's divergence limits).
    Diverged,
}

impl RunOutcome {
    /// The class's name as the files write it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Lost => "lost",
            Self::Crashed => "crashed",
            Self::Diverged => "diverged",
        }
    }

    /// The class named `s` (`None` for an unknown name).
    pub fn parse(s: &str) -> Option<Self> {
        [Self::Completed, Self::Lost, Self::Crashed, Self::Diverged]
            .into_iter()
            .find(|o| o.as_str() == s)
    }

    /// The class of a run that did (`diverged`) or did not diverge, in which `crashed`
    /// agents crashed, and that missed its plan by `miss` (m) after the bound, judged at
    /// `lost_distance` (m).
    pub fn classify(diverged: bool, crashed: usize, miss: f64, lost_distance: f64) -> Self {
        if diverged {
            Self::Diverged
        } else if crashed > 0 {
            Self::Crashed
        } else if miss > lost_distance {
            Self::Lost
        } else {
            Self::Completed
        }
    }
}

/// The largest ‖P − ξ_d‖ after the bound, else the last one (m), as a run accumulates.
#[derive(Debug, Clone, Copy, Default)]
pub struct Miss {
    after: Option<f64>,
    last: f64,
}

impl Miss {
    /// Adds the error `e` = P − ξ_d of time `t` against the position bound `bound` (s).
    pub fn add(&mut self, t: f64, e: Vec3, bound: f64) {
        let d = e.norm();
        self.last = d;
        if t > bound {
            self.after = Some(self.after.map_or(d, |m: f64| m.max(d)));
        }
    }

    /// max ‖P − ξ_d‖ over t > bound; the last ‖P − ξ_d‖ if the run ended before the bound
    /// (m). NaN propagates as "farther than any limit" (the caller's run diverged).
    pub fn distance(&self) -> f64 {
        self.after.unwrap_or(self.last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_that_ends_100_m_off_is_lost_and_one_that_returns_is_not() {
        // 10 s at 1 ms, bound 6 s: a runaway that drifts to 100 m, and a 10 m start that is
        // back within 2 cm before the bound
        let (mut away, mut back) = (Miss::default(), Miss::default());
        for k in 0..=10_000 {
            let t = k as f64 * 1e-3;
            away.add(t, Vec3::new(10.0 * t, 0.0, 0.0), 6.0);
            back.add(t, Vec3::new(0.0, 10.0 * (-2.0 * t).exp(), 0.0), 6.0);
        }
        assert!(
            (away.distance() - 100.0).abs() < 1e-9,
            "{}",
            away.distance()
        );
        assert!(back.distance() < 1e-4, "{}", back.distance());
        assert_eq!(
            RunOutcome::classify(false, 0, away.distance(), 1.0),
            RunOutcome::Lost
        );
        assert_eq!(
            RunOutcome::classify(false, 0, back.distance(), 1.0),
            RunOutcome::Completed
        );
        assert_eq!(
            RunOutcome::classify(true, 0, back.distance(), 1.0),
            RunOutcome::Diverged
        );
        // a crash outranks lost and completed, a divergence outranks a crash
        assert_eq!(
            RunOutcome::classify(false, 1, away.distance(), 1.0),
            RunOutcome::Crashed
        );
        assert_eq!(
            RunOutcome::classify(false, 2, back.distance(), 1.0),
            RunOutcome::Crashed
        );
        assert_eq!(
            RunOutcome::classify(true, 1, back.distance(), 1.0),
            RunOutcome::Diverged
        );
    }

    #[test]
    fn a_run_shorter_than_its_bound_is_judged_by_its_last_distance() {
        let mut m = Miss::default();
        m.add(0.0, Vec3::new(0.0, 0.0, 3.0), 6.0);
        m.add(1.0, Vec3::new(0.0, 0.0, 2.0), 6.0);
        assert_eq!(m.distance(), 2.0);
        for s in ["completed", "lost", "crashed", "diverged"] {
            assert_eq!(RunOutcome::parse(s).map(RunOutcome::as_str), Some(s));
        }
        assert_eq!(RunOutcome::parse("crashed?"), None);
    }
}
