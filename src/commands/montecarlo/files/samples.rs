//! `samples.csv`: one row per sample of a variant, written and read back exactly.

use crate::Failure;
use anyhow::anyhow;
use skyform::metrics::RunOutcome;
use skyform::montecarlo::SampleResult;
use std::path::Path;

pub(super) fn write_samples(
    path: &Path,
    header: &[String],
    rows: &[SampleResult],
) -> Result<(), Failure> {
    let err = |e: csv::Error| Failure::from(anyhow!("cannot write {}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(err)?;
    w.write_record(header).map_err(err)?;
    for r in rows {
        let mut rec: Vec<String> = vec![
            r.sample.to_string(),
            r.e0.to_string(),
            r.outcome.as_str().to_string(),
            r.settling_time.map_or(String::new(), |s| s.to_string()),
            r.within_bound.to_string(),
            r.miss_distance.to_string(),
            r.yardstick_settled.to_string(),
            // empty when the sample diverged (NaN), as settling_time
            match r.error_p95.is_nan() {
                true => String::new(),
                false => r.error_p95.to_string(),
            },
        ];
        rec.extend(r.values.iter().map(f64::to_string));
        match &r.divergence {
            Some((t, q)) => rec.extend([t.to_string(), q.clone()]),
            None => rec.extend([String::new(), String::new()]),
        }
        if header.last().map(String::as_str)
            == skyform::montecarlo::ENCOUNTER_COLUMNS.last().copied()
        {
            match &r.avoidance {
                Some(a) => rec.extend([
                    a.deadlocked.to_string(),
                    a.captured.to_string(),
                    a.violations.to_string(),
                    a.crashed.to_string(),
                    a.min_separation.map_or(String::new(), |d| d.to_string()),
                    a.mean_delay.to_string(),
                    a.path_overhead.to_string(),
                ]),
                None => rec.extend(std::iter::repeat_n(
                    String::new(),
                    skyform::montecarlo::ENCOUNTER_COLUMNS.len(),
                )),
            }
        }
        w.write_record(&rec).map_err(err)?;
    }
    w.flush()
        .map_err(|e| Failure::from(anyhow!("cannot write {}: {e}", path.display())))
}

pub(super) fn read_samples(path: &Path, header: &[String]) -> Result<Vec<SampleResult>, Failure> {
    let bad = |m: String| Failure::input(anyhow!("{}: {m}", path.display()));
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    let h: Vec<String> = r
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if h != header {
        return Err(bad(format!(
            "columns {h:?} differ from the scenario's {header:?}; shards must come from the same scenario"
        )));
    }
    let f = |s: &str, what: &str| -> Result<f64, Failure> {
        s.parse()
            .map_err(|_| bad(format!("`{s}` in column {what} is not a number")))
    };
    let encounter =
        header.last().map(String::as_str) == skyform::montecarlo::ENCOUNTER_COLUMNS.last().copied();
    let mut rows = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let n = rec.len()
            - if encounter {
                skyform::montecarlo::ENCOUNTER_COLUMNS.len()
            } else {
                0
            };
        let count = |k: usize| -> Result<usize, Failure> {
            rec[k].parse().map_err(|_| {
                bad(format!(
                    "`{}` in column {} is not a count",
                    &rec[k], header[k]
                ))
            })
        };
        let avoidance = match encounter && !rec[n].is_empty() {
            false => None,
            true => Some(skyform::montecarlo::Avoidance {
                deadlocked: count(n)?,
                captured: count(n + 1)?,
                violations: count(n + 2)?,
                crashed: count(n + 3)?,
                min_separation: match &rec[n + 4] {
                    "" => None,
                    s => Some(f(s, "min_separation")?),
                },
                mean_delay: f(&rec[n + 5], "mean_delay")?,
                path_overhead: f(&rec[n + 6], "path_overhead")?,
            }),
        };
        let sample = rec[0]
            .parse()
            .map_err(|_| bad(format!("`{}` is not a sample index", &rec[0])))?;
        let Some(outcome) = RunOutcome::parse(&rec[2]) else {
            return Err(bad(format!(
                "unknown status `{}`; allowed completed, lost, crashed, diverged",
                &rec[2]
            )));
        };
        rows.push(SampleResult {
            sample,
            e0: f(&rec[1], "e0")?,
            outcome,
            miss_distance: f(&rec[5], "miss_distance")?,
            settling_time: match &rec[3] {
                "" => None,
                s => Some(f(s, "settling_time")?),
            },
            within_bound: &rec[4] == "true",
            yardstick_settled: &rec[6] == "true",
            error_p95: match &rec[7] {
                "" => f64::NAN,
                s => f(s, "error_p95")?,
            },
            values: (8..n - 2)
                .map(|k| f(&rec[k], &header[k]))
                .collect::<Result<_, _>>()?,
            divergence: match &rec[n - 2] {
                "" => None,
                t => Some((f(t, "divergence_t")?, rec[n - 1].to_string())),
            },
            avoidance,
        });
    }
    Ok(rows)
}
