//! Monte Carlo samples for `skyform.montecarlo`: the plan (checked like `skyform
//! montecarlo` checks it) and the rows of any subset of samples (a Ray task's shard, or
//! all of them), flown by the core's draw → apply → fly → row.

use crate::scenario::PyScenario;
use crate::ScenarioError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use skyform::montecarlo::{checked_draw, columns, fly, spec_for, Drawer, SampleResult, Yardstick};

/// Seed, sample count, and per variant its name and `samples.csv` columns.
type PlanInfo = (u64, u64, Vec<(String, Vec<String>)>);

struct Plan {
    seed: u64,
    samples: u64,
    yardstick: Yardstick,
    variants: Vec<(String, Drawer)>,
}

fn plan(scenario: &PyScenario, samples: Option<u64>, seed: Option<u64>) -> PyResult<Plan> {
    let s = &scenario.parsed;
    let spec = spec_for(s, seed, samples).map_err(|lines| {
        ScenarioError::new_err(format!(
            "invalid scenario\n{}",
            lines
                .iter()
                .map(|l| format!("{}: {l}", scenario.source()))
                .collect::<Vec<_>>()
                .join("\n")
        ))
    })?;
    Ok(Plan {
        seed: spec.seed,
        samples: spec.samples,
        yardstick: spec.yardstick.resolve(s),
        variants: s
            .variants
            .iter()
            .map(|v| (v.name.clone(), Drawer::new(&spec, &v.file)))
            .collect(),
    })
}

/// The seed, the sample count, and per variant its name and the columns of its
/// ``samples.csv``, for ``scenario`` with ``samples`` and ``seed`` replacing its
/// ``[montecarlo]`` values. Raises ``ScenarioError`` as ``skyform montecarlo`` refuses.
#[pyfunction]
#[pyo3(signature = (scenario, samples = None, seed = None))]
pub fn montecarlo_plan(
    scenario: &PyScenario,
    samples: Option<u64>,
    seed: Option<u64>,
) -> PyResult<PlanInfo> {
    let p = plan(scenario, samples, seed)?;
    Ok((
        p.seed,
        p.samples,
        p.variants
            .iter()
            .map(|(n, d)| (n.clone(), columns(d)))
            .collect(),
    ))
}

fn row<'py>(py: Python<'py>, cols: &[String], r: &SampleResult) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(&cols[0], r.sample)?;
    d.set_item(&cols[1], r.e0)?;
    d.set_item(&cols[2], r.outcome.as_str())?;
    d.set_item(&cols[3], r.settling_time)?;
    d.set_item(&cols[4], r.within_bound)?;
    d.set_item(&cols[5], r.miss_distance)?;
    d.set_item(&cols[6], r.yardstick_settled)?;
    // None when the sample diverged, as the empty cell of samples.csv
    d.set_item(&cols[7], (!r.error_p95.is_nan()).then_some(r.error_p95))?;
    for (c, v) in cols[8..].iter().zip(&r.values) {
        d.set_item(c, *v)?;
    }
    // then divergence_t, divergence_quantity, and for random encounters the
    // ENCOUNTER_COLUMNS (None where the sample diverged), in `columns` order
    let n = 8 + r.values.len();
    d.set_item(&cols[n], r.divergence.as_ref().map(|(t, _)| *t))?;
    d.set_item(&cols[n + 1], r.divergence.as_ref().map(|(_, q)| q.clone()))?;
    if let Some(names) = cols.get(n + 2..n + 9) {
        let a = r.avoidance.as_ref();
        d.set_item(&names[0], a.map(|a| a.deadlocked))?;
        d.set_item(&names[1], a.map(|a| a.captured))?;
        d.set_item(&names[2], a.map(|a| a.violations))?;
        d.set_item(&names[3], a.map(|a| a.crashed))?;
        d.set_item(&names[4], a.and_then(|a| a.min_separation))?;
        d.set_item(&names[5], a.map(|a| a.mean_delay))?;
        d.set_item(&names[6], a.map(|a| a.path_overhead))?;
    }
    Ok(d)
}

/// The rows of ``samples.csv`` for the sample indices ``indices`` (each < samples), per
/// variant in file order: a list of lists of dicts. Samples are flown in parallel
/// (``threads``: None = all cores); rows do not depend on threads, order or split.
#[pyfunction]
#[pyo3(signature = (scenario, indices, samples = None, seed = None, threads = None))]
pub fn montecarlo_rows<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    indices: Vec<u64>,
    samples: Option<u64>,
    seed: Option<u64>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let p = plan(scenario, samples, seed)?;
    if let Some(bad) = indices.iter().find(|&&i| i >= p.samples) {
        return Err(PyValueError::new_err(format!(
            "sample index {bad}: allowed 0 to {}",
            p.samples.saturating_sub(1)
        )));
    }
    let work = || -> Result<Vec<Vec<SampleResult>>, String> {
        // the first invalid sample (lowest index), whatever the thread count, as the CLI
        if let Some(m) = indices.par_iter().find_map_first(|&i| {
            p.variants
                .iter()
                .find_map(|(name, d)| checked_draw(d, name, p.seed, i).err())
        }) {
            return Err(m);
        }
        indices
            .par_iter()
            .map(|&i| {
                p.variants
                    .iter()
                    .map(|(name, drawer)| {
                        let (draw, file) = checked_draw(drawer, name, p.seed, i)?;
                        let flight = fly(&file, p.yardstick, &mut [])
                            .map_err(|e| format!("sample {i} failed: {e}"))?;
                        Ok(SampleResult::new(draw, &flight))
                    })
                    .collect()
            })
            .collect()
    };
    let per_sample = py
        .detach(|| match threads {
            None => Ok(work()),
            Some(0) => Err("threads must be at least 1".to_string()),
            Some(n) => rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map(|pool| pool.install(work))
                .map_err(|e| format!("cannot start {n} threads: {e}")),
        })
        .map_err(PyValueError::new_err)?
        .map_err(|m| {
            if m.contains("draws an invalid scenario") {
                ScenarioError::new_err(m)
            } else {
                PyRuntimeError::new_err(m)
            }
        })?;
    let cols: Vec<Vec<String>> = p.variants.iter().map(|(_, d)| columns(d)).collect();
    let out = PyList::empty(py);
    for (v, c) in cols.iter().enumerate() {
        let rows = PyList::empty(py);
        for s in &per_sample {
            rows.append(row(py, c, &s[v])?)?;
        }
        out.append(rows)?;
    }
    Ok(out)
}
