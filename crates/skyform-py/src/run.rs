//! `skyform.run`: one variant run as `skyform run` runs it, with `summary.json` and the
//! columns of `timeseries.csv` kept in memory.

use crate::convert::json;
use crate::scenario::PyScenario;
use numpy::PyArray1;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use skyform::metrics::{merge_activations, MetricsObserver, RunSummary};
use skyform::scenario::output::{column_name, is_flag, COLUMNS};
use skyform::scenario::ScenarioFile;
use skyform::sim::{run as execute, Observer, SimError, StepView, World};

/// The rows `timeseries.csv` would hold (the `[output]` agents and columns), column by
/// column.
#[derive(Default)]
struct Columns {
    every: u64,
    agents: Option<Vec<u64>>,
    cols: Vec<usize>,
    t: Vec<f64>,
    agent: Vec<i64>,
    values: Vec<Vec<f64>>,
    row: Vec<f64>,
}

impl Observer for Columns {
    fn observe(&mut self, step: &StepView<'_>) -> Result<(), SimError> {
        if !step.step.is_multiple_of(self.every) {
            return Ok(());
        }
        let sensing = self.cols.iter().any(|k| *k >= COLUMNS.len());
        for s in step.samples {
            if let Some(list) = &self.agents {
                if !list.contains(&(s.agent as u64)) {
                    continue;
                }
            }
            self.t.push(step.t);
            self.agent.push(s.agent as i64);
            skyform::sim::columns::row(s, step.sensed.get(s.agent), sensing, &mut self.row);
            for (col, k) in self.values.iter_mut().zip(&self.cols) {
                col.push(self.row[*k]);
            }
        }
        Ok(())
    }
}

/// Runs a validated file with metrics and the column recorder (the command line's
/// `run_variant` without files and progress).
fn simulate(file: &ScenarioFile) -> Result<(RunSummary, Columns), SimError> {
    let mut world = World::new(file.world_setup());
    let obstacles = file.planner.map(|_| file.obstacles.clone());
    let mut metrics = MetricsObserver::new(file.metrics, file.bounds(), obstacles)
        .with_collisions(file.collision_model());
    let picked = file.output.column_indices();
    let mut cols = Columns {
        every: file.simulation.output_every,
        agents: file.output.agents.clone(),
        values: vec![Vec::new(); picked.len()],
        cols: picked,
        ..Columns::default()
    };
    execute(&mut world, file.steps(), &mut [&mut metrics, &mut cols])?;
    let mut summary = metrics
        .into_summary()
        .ok_or_else(|| SimError::Observer("the run ended without a summary".into()))?;
    // as `skyform run` writes summary.json: flickering activations merged
    summary.vf_activations = merge_activations(&summary.vf_activations, file.output.vf_merge_gap);
    Ok((summary, cols))
}

/// The result of :func:`skyform.run`.
#[pyclass(name = "Run", module = "skyform", frozen)]
pub struct PyRun {
    status: String,
    summary: Py<PyAny>,
    timeseries: Py<PyDict>,
}

#[pymethods]
impl PyRun {
    /// ``"completed"``, ``"lost"``, ``"crashed"`` or ``"diverged"``.
    #[getter]
    fn status(&self) -> String {
        self.status.clone()
    }

    /// The dict ``summary.json`` holds (scenario, variant, metrics, parameters).
    #[getter]
    fn summary(&self, py: Python<'_>) -> Py<PyAny> {
        self.summary.clone_ref(py)
    }

    /// The columns of ``timeseries.csv`` as numpy arrays (``t``, ``agent``, ...; the
    /// ``[output]`` agents and columns, whatever its ``format``).
    #[getter]
    fn timeseries(&self, py: Python<'_>) -> Py<PyDict> {
        self.timeseries.clone_ref(py)
    }

    /// The time series as a ``pandas.DataFrame`` (needs pandas).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pd = py.import("pandas").map_err(|e| {
            pyo3::exceptions::PyImportError::new_err(format!(
                "Run.to_pandas needs pandas (pip install pandas): {e}"
            ))
        })?;
        pd.call_method1("DataFrame", (self.timeseries.bind(py),))
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let n = self.timeseries.bind(py).len();
        Ok(format!("Run(status={:?}, columns={n})", self.status))
    }
}

/// Runs one variant of a scenario as ``skyform run`` does and returns a :class:`Run`.
///
/// ``variant``: the variant's name (``None``: the only one). ``threads``: worker threads
/// for this run (``None``: all cores); results do not depend on it. A diverged run is a
/// result (``Run.status == "diverged"``, ``Run.summary["divergence"]``), not an error.
///
/// The :class:`Run` holds ``status`` (``"completed"``, ``"lost"``, ``"crashed"`` or ``"diverged"``), ``summary`` (the
/// dict ``summary.json`` holds), ``timeseries`` (the columns of ``timeseries.csv`` as
/// numpy arrays, following ``[output]``) and ``to_pandas()``. Nothing is written to disk.
///
/// Example::
///
///     s = skyform.Scenario.load("scenarios/paper-4.1-ptsmc.toml").set("simulation.duration", 5)
///     r = skyform.run(s)
///     r.summary["agents"][0], r.timeseries["ez"]
///
/// Raises ``TypeError`` when ``scenario`` is not a :class:`Scenario`, ``KeyError`` for an
/// unknown variant, ``ValueError`` when none is named but there are several, or for
/// ``threads=0``; scenario errors were raised as :class:`ScenarioError` when it was made.
#[pyfunction]
#[pyo3(signature = (scenario, variant = None, threads = None))]
pub fn run(
    py: Python<'_>,
    scenario: &PyScenario,
    variant: Option<&str>,
    threads: Option<usize>,
) -> PyResult<PyRun> {
    let v = scenario.variant(variant)?;
    let file = v.file.clone();
    let result = py.detach(|| match threads {
        None => Ok(simulate(&file)),
        Some(0) => Err("threads must be at least 1".to_string()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(|| simulate(&file)))
            .map_err(|e| format!("cannot start {n} threads: {e}")),
    });
    let (summary, cols) = result
        .map_err(PyValueError::new_err)?
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let mut doc = serde_json::Map::new();
    doc.insert("scenario".into(), scenario.result_name().into());
    doc.insert("variant".into(), v.name.clone().into());
    let to_value = |x: serde_json::Result<serde_json::Value>| {
        x.map_err(|e| PyRuntimeError::new_err(format!("cannot convert the summary: {e}")))
    };
    if let serde_json::Value::Object(m) = to_value(serde_json::to_value(&summary))? {
        doc.extend(m);
    }
    doc.insert("parameters".into(), to_value(serde_json::to_value(&file))?);
    let ts = PyDict::new(py);
    ts.set_item("t", PyArray1::from_vec(py, cols.t))?;
    ts.set_item("agent", PyArray1::from_vec(py, cols.agent))?;
    for (k, col) in cols.cols.iter().zip(cols.values) {
        if is_flag(*k) {
            let flags: Vec<bool> = col.iter().map(|v| *v != 0.0).collect();
            ts.set_item(column_name(*k), PyArray1::from_vec(py, flags))?;
        } else {
            ts.set_item(column_name(*k), PyArray1::from_vec(py, col))?;
        }
    }
    Ok(PyRun {
        status: summary.status.to_string(),
        summary: json(py, &serde_json::Value::Object(doc))?.unbind(),
        timeseries: ts.unbind(),
    })
}
