//! One yardstick for every variant of a comparison (`[montecarlo.yardstick]`; ours).
//!
//! Each controller has its own bound (T_c1 + T_c2 for PTSMC and the skyform design, the
//! FTSMC, SE(3) and PX4 laws' own), and `within_bound` judges a sample by it at
//! `metrics.position_tol`. A comparison needs one more judgement that is the same for
//! every variant: **settled to `tolerance` by `time`** (every axis of every agent within
//! `tolerance` from `time` on, the run neither lost nor diverged nor crashed, no deadlock
//! or capture), and the **95th-percentile error after `time`**: per agent the 95th
//! percentile (nearest rank) of ‖P − ξ_d‖ over the steps with t > `time`, the worst agent's.
//! The defaults are the scenario's `metrics.position_tol` and the *latest* of the
//! variants' own bounds, so no variant is judged earlier than by its own bound.

use crate::metrics::ErrorAcc;
use crate::scenario::Scenario;
use crate::sim::{Observer, SimError, StepView};
use serde::{Deserialize, Serialize};

/// `[montecarlo.yardstick]` as written: either field may be left out.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct YardstickFile {
    /// The tolerance (m), > 0. Default `metrics.position_tol`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tolerance: Option<f64>,
    /// The time (s), > 0 and before the end of the run. Default the latest of the
    /// variants' own position bounds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub time: Option<f64>,
}

/// The yardstick every variant is judged by.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Yardstick {
    /// Tolerance on every axis of every agent (m).
    pub tolerance: f64,
    /// Settled by this time (s); the error percentile is taken after it.
    pub time: f64,
}

/// (field path, message naming the value and the allowed range).
type Problem = (String, String);

impl YardstickFile {
    /// Neither field given.
    pub fn is_default(&self) -> bool {
        *self == Self::default()
    }

    /// The yardstick of `scenario`: the given fields, the rest from its variants.
    pub fn resolve(&self, scenario: &Scenario) -> Yardstick {
        let first = &scenario.variants[0].file;
        Yardstick {
            tolerance: self.tolerance.unwrap_or(first.metrics.position_tol),
            time: self.time.unwrap_or_else(|| {
                scenario
                    .variants
                    .iter()
                    .map(|v| v.file.bounds().position)
                    .fold(0.0, f64::max)
            }),
        }
    }

    /// The given fields' ranges (the time against a run lasting `duration` s).
    pub fn check(&self, duration: f64) -> Vec<Problem> {
        let mut out = Vec::new();
        if let Some(x) = self.tolerance {
            if !(x.is_finite() && x > 0.0) {
                out.push((
                    "montecarlo.yardstick.tolerance".into(),
                    format!("= {x} m is out of range; allowed (0, inf) m"),
                ));
            }
        }
        if let Some(t) = self.time {
            if !(t.is_finite() && t > 0.0 && t < duration) {
                out.push((
                    "montecarlo.yardstick.time".into(),
                    format!(
                        "= {t} s is out of range; allowed (0, {duration}) s (before simulation.duration)"
                    ),
                ));
            }
        }
        out
    }
}

/// The 95th percentile (nearest rank: the ⌈0.95 n⌉-th smallest) of `v`; NaN sorts last,
/// as farther than anything. `None` for an empty `v`.
pub fn p95(v: &mut [f64]) -> Option<f64> {
    percentile(v, 0.95)
}

/// The `q` quantile of `v` by nearest rank (⌈q n⌉-th smallest, at least the first); NaN
/// sorts last. `None` for an empty `v`.
pub fn percentile(v: &mut [f64], q: f64) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(|a, b| match (a.is_nan(), b.is_nan()) {
        (false, false) => a.total_cmp(b),
        (a, b) => a.cmp(&b),
    });
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
    Some(v[rank - 1])
}

/// Accumulates one run against a [`Yardstick`].
#[derive(Debug, Clone)]
pub(crate) struct YardstickAcc {
    y: Yardstick,
    axes: Vec<[ErrorAcc; 3]>,
    after: Vec<Vec<f64>>,
    last: Vec<f64>,
}

impl YardstickAcc {
    pub(crate) fn new(y: Yardstick) -> Self {
        Self {
            y,
            axes: Vec::new(),
            after: Vec::new(),
            last: Vec::new(),
        }
    }

    /// Every axis of every agent within the tolerance from the yardstick's time on.
    pub(crate) fn settled(&self) -> bool {
        !self.axes.is_empty()
            && self
                .axes
                .iter()
                .flatten()
                .all(|a| a.stats().settling_time.is_some_and(|s| s <= self.y.time))
    }

    /// The worst agent's 95th-percentile ‖P − ξ_d‖ after the time (m); its last error
    /// where the run ended before the time; NaN if the run diverged (a NaN error).
    pub(crate) fn error_p95(&mut self) -> f64 {
        self.after
            .iter_mut()
            .zip(&self.last)
            .map(|(v, &last)| p95(v).unwrap_or(last))
            .fold(0.0, |m: f64, e| {
                if e.is_nan() || m.is_nan() {
                    f64::NAN
                } else {
                    m.max(e)
                }
            })
    }
}

impl Observer for YardstickAcc {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if self.axes.is_empty() {
            let n = step.samples.len();
            self.axes = vec![Default::default(); n];
            self.after = vec![Vec::new(); n];
            self.last = vec![0.0; n];
        }
        for (k, s) in step.samples.iter().enumerate() {
            for (i, a) in self.axes[k].iter_mut().enumerate() {
                a.add(step.t, s.e[i], self.y.tolerance, self.y.time);
            }
            let d = s.e.norm();
            self.last[k] = d;
            if step.t > self.y.time {
                self.after[k].push(d);
            }
        }
        Ok(())
    }
}

/// Over a variant's samples: how many settled by the yardstick, and the distribution of
/// their 95th-percentile errors after its time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct YardstickTally {
    /// The yardstick.
    #[serde(flatten)]
    pub yardstick: Yardstick,
    /// Samples settled to the tolerance by the time.
    pub settled: u64,
    /// settled / samples.
    pub rate: f64,
    /// Wilson 95 % interval of the rate.
    pub wilson95: [f64; 2],
    /// Median over the samples of the sample's 95th-percentile error after the time (m;
    /// `null` if the median sample diverged).
    pub error_p95_median: Option<f64>,
    /// 95th percentile over the samples of the same (m; `null` if that sample diverged).
    pub error_p95_p95: Option<f64>,
}

impl YardstickTally {
    /// The tally of the samples' (settled, error_p95) pairs.
    pub fn new(yardstick: Yardstick, rows: impl Iterator<Item = (bool, f64)>) -> Self {
        let (mut settled, mut errors) = (0u64, Vec::new());
        for (s, e) in rows {
            settled += u64::from(s);
            errors.push(e);
        }
        let n = errors.len() as u64;
        let finite = |x: Option<f64>| x.filter(|x| x.is_finite());
        Self {
            yardstick,
            settled,
            rate: if n > 0 {
                settled as f64 / n as f64
            } else {
                0.0
            },
            wilson95: super::wilson95(settled, n).unwrap_or([0.0, 1.0]),
            error_p95_median: finite(percentile(&mut errors, 0.5)),
            error_p95_p95: finite(p95(&mut errors)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nearest_rank_percentiles_of_one_to_twenty() {
        // 1..=20: ⌈0.95·20⌉ = 19th smallest is 19; the median ⌈0.5·20⌉ = 10th is 10
        let mut v: Vec<f64> = (1..=20).rev().map(f64::from).collect();
        assert_eq!(p95(&mut v), Some(19.0));
        assert_eq!(percentile(&mut v, 0.5), Some(10.0));
        // a NaN (a diverged sample) is the largest
        let mut w = vec![1.0, f64::NAN, 3.0];
        assert!(p95(&mut w).is_some_and(f64::is_nan));
        assert_eq!(percentile(&mut w, 0.5), Some(3.0));
        assert_eq!(p95(&mut []), None);
    }

    #[test]
    fn tally_counts_and_drops_a_diverged_percentile() {
        let y = Yardstick {
            tolerance: 0.02,
            time: 6.0,
        };
        let rows = [(true, 0.01), (false, 0.5), (true, 0.015), (false, f64::NAN)];
        let t = YardstickTally::new(y, rows.into_iter());
        assert_eq!(t.settled, 2);
        assert_eq!(t.rate, 0.5);
        // sorted 0.01, 0.015, 0.5, NaN: median = 2nd = 0.015, p95 = 4th = NaN → null
        assert_eq!(t.error_p95_median, Some(0.015));
        assert_eq!(t.error_p95_p95, None);
    }

    #[test]
    fn bad_fields_name_field_value_and_range() {
        let f = YardstickFile {
            tolerance: Some(0.0),
            time: Some(12.0),
        };
        let p = f.check(10.0);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].0, "montecarlo.yardstick.tolerance");
        assert!(p[0].1.contains("= 0 m") && p[0].1.contains("(0, inf)"));
        assert_eq!(p[1].0, "montecarlo.yardstick.time");
        assert!(p[1].1.contains("= 12 s") && p[1].1.contains("(0, 10)"));
        assert!(YardstickFile::default().check(10.0).is_empty());
    }
}
