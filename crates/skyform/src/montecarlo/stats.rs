//! Rates with Wilson score intervals, log-spaced e0 bins, the worst samples and the
//! paired comparison of variants.

use super::sample::SampleResult;
use super::spec::PositionError;
use super::yardstick::{Yardstick, YardstickTally};
use crate::metrics::RunOutcome;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// z of a two-sided 95 % normal interval, Φ⁻¹(0.975).
pub const Z95: f64 = 1.959_963_984_540_054;

/// The Wilson score interval of k successes in n trials at 95 %, clamped to [0, 1];
/// `None` for n = 0:
/// (p̂ + z²/2n ± z √(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n), p̂ = k/n.
///
/// ```
/// use skyform::montecarlo::wilson95;
/// let [lo, hi] = wilson95(5, 10).unwrap();
/// assert!((lo - 0.2366).abs() < 1e-4 && (hi - 0.7634).abs() < 1e-4);
/// ```
pub fn wilson95(k: u64, n: u64) -> Option<[f64; 2]> {
    if n == 0 {
        return None;
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n;
    let center = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // at k = 0 and k = n the ends are exactly 0 and 1 (centre ∓ half cancel exactly)
    let lo = if k == 0.0 {
        0.0
    } else {
        (center - half).max(0.0)
    };
    let hi = if k == n {
        1.0
    } else {
        (center + half).min(1.0)
    };
    Some([lo, hi])
}

/// The edges of the e0 bins: `bins` log-spaced bins over the radius range,
/// edge_k = lo · (hi/lo)^(k/bins); one bin [v, v] for a fixed radius.
pub fn bin_edges(position_error: &PositionError, bins: u64) -> Vec<f64> {
    let [lo, hi] = position_error.bounds();
    if lo >= hi {
        return vec![lo, hi];
    }
    let n = bins.max(1);
    let mut edges: Vec<f64> = (0..=n)
        .map(|k| lo * (hi / lo).powf(k as f64 / n as f64))
        .collect();
    edges[0] = lo;
    edges[n as usize] = hi;
    edges
}

/// The bin of `e0` (the outer bins take anything beyond the range).
fn bin_of(edges: &[f64], e0: f64) -> usize {
    let inner = &edges[1..edges.len() - 1];
    inner.partition_point(|&e| e <= e0)
}

/// One e0 bin of `montecarlo.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    /// Lower edge (m).
    pub e0_min: f64,
    /// Upper edge (m).
    pub e0_max: f64,
    /// Samples in the bin.
    pub n: u64,
    /// Of which within the bound.
    pub within_bound: u64,
    /// within_bound / n (`null` for an empty bin).
    pub rate: Option<f64>,
    /// Wilson 95 % interval (`null` for an empty bin).
    pub wilson95: Option<[f64; 2]>,
}

/// The certificate of one variant: what `montecarlo.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Tally {
    /// Samples flown.
    pub samples: u64,
    /// Of which completed (ran to the end, within `metrics.lost_distance` after the bound).
    pub completed: u64,
    /// Of which lost (ran to the end, farther than `metrics.lost_distance` after the bound).
    pub lost: u64,
    /// Of which crashed (an agent crashed under `[collisions]` `on_contact = "crash"`;
    /// ours). Absent from files written before the class existed: read as 0.
    #[serde(default)]
    pub crashed: u64,
    /// Of which diverged.
    pub diverged: u64,
    /// Completed and settled no later than the bound.
    pub within_bound: u64,
    /// within_bound / samples.
    pub rate: f64,
    /// Wilson 95 % interval of the rate.
    pub wilson95: [f64; 2],
    /// The position bound (s).
    pub bound: f64,
    /// Upper e0 edge of the last bin of the run of consecutive non-empty bins, from the
    /// smallest e0, in which every bin has rate ≥ 0.99 (`null` if the first non-empty bin
    /// has less).
    pub rate99_up_to_e0: Option<f64>,
    /// The bin of largest e0 with rate ≥ 0.99, wherever it is (`null` if none).
    pub largest_bin_rate99: Option<[f64; 2]>,
    /// Per log-spaced e0 bin.
    pub bins: Vec<Bin>,
    /// Judged by the comparison's common yardstick (the same for every variant).
    pub yardstick: YardstickTally,
}

impl Tally {
    /// Counts `rows` into the bins with `edges` ([`bin_edges`]); `yardstick` is the one
    /// their `yardstick_settled` and `error_p95` were flown against.
    pub fn new(rows: &[SampleResult], edges: &[f64], bound: f64, yardstick: Yardstick) -> Self {
        let mut bins: Vec<Bin> = edges
            .windows(2)
            .map(|w| Bin {
                e0_min: w[0],
                e0_max: w[1],
                n: 0,
                within_bound: 0,
                rate: None,
                wilson95: None,
            })
            .collect();
        for r in rows {
            let b = &mut bins[bin_of(edges, r.e0)];
            b.n += 1;
            b.within_bound += u64::from(r.within_bound);
        }
        for b in &mut bins {
            b.rate = (b.n > 0).then(|| b.within_bound as f64 / b.n as f64);
            b.wilson95 = wilson95(b.within_bound, b.n);
        }
        let ok = |b: &Bin| b.rate.is_some_and(|r| r >= 0.99);
        // empty bins hold no evidence either way: skipped
        let run = bins
            .iter()
            .filter(|b| b.n > 0)
            .take_while(|b| ok(b))
            .last()
            .map(|b| b.e0_max);
        let largest = bins
            .iter()
            .rev()
            .find(|b| ok(b))
            .map(|b| [b.e0_min, b.e0_max]);
        let samples = rows.len() as u64;
        let count = |o: RunOutcome| rows.iter().filter(|r| r.outcome == o).count() as u64;
        let within = rows.iter().filter(|r| r.within_bound).count() as u64;
        Self {
            samples,
            completed: count(RunOutcome::Completed),
            lost: count(RunOutcome::Lost),
            crashed: count(RunOutcome::Crashed),
            diverged: count(RunOutcome::Diverged),
            within_bound: within,
            rate: if samples > 0 {
                within as f64 / samples as f64
            } else {
                0.0
            },
            wilson95: wilson95(within, samples).unwrap_or([0.0, 1.0]),
            bound,
            rate99_up_to_e0: run,
            largest_bin_rate99: largest,
            bins,
            yardstick: YardstickTally::new(
                yardstick,
                rows.iter().map(|r| (r.yardstick_settled, r.error_p95)),
            ),
        }
    }
}

/// Badness order: diverged first (earliest first), then crashed, then by how far the sample misses its
/// plan after the bound (farthest first), then never settled before settled, then the
/// longest settling; ties by sample index.
fn badness(a: &SampleResult, b: &SampleResult) -> Ordering {
    let key = |r: &SampleResult| match &r.divergence {
        Some((t, _)) => (0, *t, 0, 0.0),
        None if r.outcome == RunOutcome::Crashed => (1, -r.miss_distance, 0, 0.0),
        None => (
            2,
            -r.miss_distance,
            u8::from(r.settling_time.is_some()),
            -r.settling_time.unwrap_or(0.0),
        ),
    };
    let (ka, kb) = (key(a), key(b));
    ka.0.cmp(&kb.0)
        .then(ka.1.total_cmp(&kb.1))
        .then(ka.2.cmp(&kb.2))
        .then(ka.3.total_cmp(&kb.3))
        .then(a.sample.cmp(&b.sample))
}

/// Indices into `rows` of the `count` worst samples, worst first.
pub fn worst_order(rows: &[SampleResult], count: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..rows.len()).collect();
    idx.sort_by(|&i, &j| badness(&rows[i], &rows[j]));
    idx.truncate(count);
    idx
}

/// How two variants fared on the same samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PairCounts {
    /// Both within the bound.
    pub both: u64,
    /// Only the first.
    pub first_only: u64,
    /// Only the second.
    pub second_only: u64,
    /// Neither.
    pub neither: u64,
}

/// Counts over rows of the same samples (same order) of two variants.
pub fn pair_counts(a: &[SampleResult], b: &[SampleResult]) -> PairCounts {
    let mut c = PairCounts {
        both: 0,
        first_only: 0,
        second_only: 0,
        neither: 0,
    };
    for (x, y) in a.iter().zip(b) {
        debug_assert_eq!(x.sample, y.sample);
        match (x.within_bound, y.within_bound) {
            (true, true) => c.both += 1,
            (true, false) => c.first_only += 1,
            (false, true) => c.second_only += 1,
            (false, false) => c.neither += 1,
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_matches_hand_computed_values() {
        // z = 1.959964, z² = 3.841459. 0/10: hi = (z²/10)/(1 + z²/10) = 0.277533
        let [lo, hi] = wilson95(0, 10).unwrap();
        assert_eq!(lo, 0.0);
        assert!((hi - 0.277_533).abs() < 1e-6, "{hi}");
        // 10/10: the mirror image
        let [lo, hi] = wilson95(10, 10).unwrap();
        assert!((lo - 0.722_467).abs() < 1e-6, "{lo}");
        assert_eq!(hi, 1.0);
        // 99/100: centre 0.971873, half 0.026359 → [0.945514, 0.998233]
        let [lo, hi] = wilson95(99, 100).unwrap();
        assert!(
            (lo - 0.945_514).abs() < 1e-6 && (hi - 0.998_233).abs() < 1e-6,
            "{lo} {hi}"
        );
        assert_eq!(wilson95(0, 0), None);
    }

    const Y: Yardstick = Yardstick {
        tolerance: 0.01,
        time: 6.0,
    };

    fn row(sample: u64, e0: f64, within: bool) -> SampleResult {
        SampleResult {
            sample,
            e0,
            outcome: RunOutcome::Completed,
            miss_distance: if within { 0.001 } else { 0.05 },
            settling_time: Some(if within { 1.0 } else { 9.0 }),
            within_bound: within,
            yardstick_settled: within,
            error_p95: if within { 0.001 } else { 0.04 },
            values: Vec::new(),
            divergence: None,
            avoidance: None,
        }
    }

    #[test]
    fn encounter_rates_count_a_diverged_sample_as_a_deadlock_and_average_the_rest() {
        use crate::montecarlo::Avoidance;
        let a = |captured, delay| Avoidance {
            deadlocked: 0,
            captured,
            violations: 0,
            crashed: 0,
            min_separation: Some(2.0),
            mean_delay: delay,
            path_overhead: 0.0,
        };
        let mut rows = vec![row(0, 0.0, true), row(1, 0.0, false), row(2, 0.0, false)];
        rows[0].avoidance = Some(a(0, 1.0));
        rows[1].avoidance = Some(a(1, 3.0));
        rows[2].outcome = RunOutcome::Diverged;
        let r = EncounterRates::of(&rows).unwrap();
        assert_eq!(
            (r.deadlock.count, r.capture.count, r.passed.count),
            (1, 1, 1)
        );
        assert_eq!(r.crash.count, 0);
        assert_eq!(r.mean_delay.mean, 2.0);
        // s = √2, half-width 1.96·√2/√2
        assert!((r.mean_delay.ci95[1] - 2.0 - 1.959964).abs() < 1e-12);
        assert_eq!(r.min_separation, Some(2.0));
    }

    #[test]
    fn the_99_percent_run_skips_empty_bins_and_stops_at_the_first_low_one() {
        let edges = [0.01, 0.1, 1.0, 10.0, 100.0];
        // bin 0 empty, bin 1 all within, bin 2 half, bin 3 all within
        let rows = [
            row(0, 0.5, true),
            row(1, 0.6, true),
            row(2, 5.0, true),
            row(3, 6.0, false),
            row(4, 50.0, true),
        ];
        let t = Tally::new(&rows, &edges, 5.5, Y);
        assert_eq!(t.bins[0].n, 0);
        assert_eq!(t.bins[0].rate, None);
        assert_eq!(t.rate99_up_to_e0, Some(1.0));
        assert_eq!(t.largest_bin_rate99, Some([10.0, 100.0]));
        assert_eq!((t.within_bound, t.samples, t.rate), (4, 5, 0.8));
        assert_eq!(worst_order(&rows, 2), vec![3, 0]);
    }

    #[test]
    fn the_worst_are_diverged_first_then_the_farthest_miss() {
        // a 2 cm wander that never settles, a lost 100 m runaway, a 1 m miss that settles
        // late, a diverged sample and a good one
        let mut rows = vec![
            row(0, 1.0, false),
            row(1, 1.0, false),
            row(2, 1.0, false),
            row(3, 1.0, false),
            row(4, 1.0, true),
        ];
        rows[0].settling_time = None;
        rows[0].miss_distance = 0.02;
        rows[1].outcome = RunOutcome::Lost;
        rows[1].settling_time = None;
        rows[1].miss_distance = 100.0;
        rows[2].miss_distance = 1.0;
        rows[3].outcome = RunOutcome::Diverged;
        rows[3].divergence = Some((2.5, "speed".into()));
        assert_eq!(worst_order(&rows, 5), vec![3, 1, 2, 0, 4]);
        let t = Tally::new(&rows, &[0.01, 10.0], 6.0, Y);
        assert_eq!((t.completed, t.lost, t.diverged), (3, 1, 1));
        // a crashed sample comes right after the diverged one, and is counted as crashed
        rows[4].outcome = RunOutcome::Crashed;
        rows[4].within_bound = false;
        assert_eq!(worst_order(&rows, 5), vec![3, 4, 1, 2, 0]);
        let t = Tally::new(&rows, &[0.01, 10.0], 6.0, Y);
        assert_eq!(
            (t.completed, t.lost, t.crashed, t.diverged, t.within_bound),
            (2, 1, 1, 1, 0)
        );
    }

    #[test]
    fn bins_are_log_spaced_and_cover_the_range() {
        let pe = PositionError::LogUniform {
            range: [0.01, 10.0],
        };
        let e = bin_edges(&pe, 3);
        assert_eq!(e.len(), 4);
        assert_eq!((e[0], e[3]), (0.01, 10.0));
        assert!((e[1] - 0.1).abs() < 1e-12 && (e[2] - 1.0).abs() < 1e-12);
        assert_eq!(bin_of(&e, 0.01), 0);
        assert_eq!(bin_of(&e, 0.5), 1);
        assert_eq!(bin_of(&e, 10.0), 2);
        assert_eq!(bin_of(&e, 0.009), 0);
    }
}

/// A rate with its Wilson 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    /// Samples counted.
    pub count: u64,
    /// count / samples.
    pub rate: f64,
    /// Wilson 95 % interval.
    pub wilson95: [f64; 2],
}

/// A mean with its normal-approximation 95 % interval, mean ± 1.96 s/√n.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Mean {
    /// Mean.
    pub mean: f64,
    /// [mean − 1.96 s/√n, mean + 1.96 s/√n] (the mean twice for n < 2).
    pub ci95: [f64; 2],
}

fn mean(xs: &[f64]) -> Mean {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n.max(1.0);
    let half = if xs.len() > 1 {
        let var = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        1.959964 * (var / n).sqrt()
    } else {
        0.0
    };
    Mean {
        mean: m,
        ci95: [m - half, m + half],
    }
}

/// The random-encounter rates of one variant (`montecarlo.json` `encounters`): a
/// diverged sample counts as deadlocked (it did not pass) and is left out of the means.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EncounterRates {
    /// Samples with a deadlocked agent (or diverged).
    pub deadlock: Rate,
    /// Samples with a captured agent.
    pub capture: Rate,
    /// Samples with a separation violation.
    pub separation_violation: Rate,
    /// Samples in which an agent crashed (`[collisions]`; ours).
    pub crash: Rate,
    /// Samples that passed (none of the three, completed).
    pub passed: Rate,
    /// Closest separation over all samples (m).
    pub min_separation: Option<f64>,
    /// Mean final along-track delay per agent (s).
    pub mean_delay: Mean,
    /// Mean path-length overhead (flown / reference − 1).
    pub path_overhead: Mean,
}

impl EncounterRates {
    /// The rates of random-encounter rows (`None` for no rows).
    pub fn of(rows: &[SampleResult]) -> Option<Self> {
        if rows.is_empty() {
            return None;
        }
        let n = rows.len() as u64;
        let rate = |f: &dyn Fn(&SampleResult) -> bool| {
            let count = rows.iter().filter(|r| f(r)).count() as u64;
            Rate {
                count,
                rate: count as f64 / n as f64,
                wilson95: wilson95(count, n).unwrap_or([0.0, 1.0]),
            }
        };
        let a: Vec<_> = rows.iter().filter_map(|r| r.avoidance).collect();
        Some(Self {
            deadlock: rate(&|r| r.avoidance.is_none_or(|a| a.deadlocked > 0)),
            capture: rate(&|r| r.avoidance.is_some_and(|a| a.captured > 0)),
            separation_violation: rate(&|r| r.avoidance.is_some_and(|a| a.violations > 0)),
            crash: rate(&|r| r.outcome == RunOutcome::Crashed),
            passed: rate(&|r| r.within_bound),
            min_separation: a.iter().filter_map(|a| a.min_separation).reduce(f64::min),
            mean_delay: mean(&a.iter().map(|a| a.mean_delay).collect::<Vec<_>>()),
            path_overhead: mean(&a.iter().map(|a| a.path_overhead).collect::<Vec<_>>()),
        })
    }
}
