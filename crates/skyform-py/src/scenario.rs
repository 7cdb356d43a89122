//! `skyform.Scenario`: scenario text with `--set` style overrides, validated by the core
//! at every change.

use crate::convert::{json, to_toml};
use crate::ScenarioError;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use skyform::scenario::{Scenario, ScenarioFile};

/// A validated scenario: the TOML text, the overrides set on it, and the core's parse.
#[pyclass(name = "Scenario", module = "skyform", from_py_object)]
#[derive(Clone)]
pub struct PyScenario {
    /// Where the text came from, as error messages name it.
    source: String,
    /// The default result name: the file's `name`, else the file stem.
    stem: String,
    text: String,
    overrides: Vec<(String, toml::Value)>,
    pub(crate) parsed: Scenario,
}

/// The command line's message for a scenario error.
pub fn error(source: &str, e: &skyform::scenario::ScenarioError) -> PyErr {
    ScenarioError::new_err(format!(
        "invalid scenario\n{}",
        e.report(source, "Scenario.set")
    ))
}

impl PyScenario {
    fn parse(
        source: String,
        stem: String,
        text: String,
        overrides: Vec<(String, toml::Value)>,
    ) -> PyResult<Self> {
        let parsed = Scenario::from_toml_with(&text, &overrides).map_err(|e| error(&source, &e))?;
        Ok(Self {
            source,
            stem,
            text,
            overrides,
            parsed,
        })
    }

    /// The result name (`summary.json`'s "scenario"): the file's `name`, else its stem.
    pub fn result_name(&self) -> &str {
        if self.parsed.name.is_empty() {
            &self.stem
        } else {
            &self.parsed.name
        }
    }

    /// The validated file of a variant (`None`: the only one).
    pub fn variant(&self, name: Option<&str>) -> PyResult<&skyform::scenario::Variant> {
        let names = || {
            self.parsed
                .variants
                .iter()
                .map(|v| v.name.clone())
                .collect::<Vec<_>>()
        };
        match name {
            None if self.parsed.variants.len() == 1 => Ok(&self.parsed.variants[0]),
            None => Err(PyValueError::new_err(format!(
                "the scenario has variants {:?}: pass variant=NAME",
                names()
            ))),
            Some(n) => self
                .parsed
                .variants
                .iter()
                .find(|v| v.name == n)
                .ok_or_else(|| {
                    PyKeyError::new_err(format!(
                        "no variant \"{n}\": the scenario's variants are {:?}",
                        names()
                    ))
                }),
        }
    }

    /// The validated file of a variant.
    pub fn file(&self, name: Option<&str>) -> PyResult<ScenarioFile> {
        Ok(self.variant(name)?.file.clone())
    }

    /// Where the text came from, as messages name it.
    pub fn source(&self) -> &str {
        &self.source
    }
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file. Raises ``ScenarioError`` with the command
    /// line's message when it is invalid, ``OSError`` when it cannot be read.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path).map_err(|e| {
            pyo3::exceptions::PyOSError::new_err(format!(
                "cannot read scenario file {}: {e}",
                path.display()
            ))
        })?;
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("run")
            .to_string();
        Self::parse(path.display().to_string(), stem, text, Vec::new())
    }

    /// Validates scenario text (TOML). ``name`` is used in messages and as the result
    /// name when the text has no ``name``.
    #[staticmethod]
    #[pyo3(signature = (text, name = "scenario"))]
    fn from_toml(text: String, name: &str) -> PyResult<Self> {
        Self::parse(format!("<{name}>"), name.to_string(), text, Vec::new())
    }

    /// Sets a dotted path like ``--set PATH=VALUE`` does (``"controller.filter.omega"``,
    /// ``"variant:path"`` for one variant) and validates again. Raises ``ScenarioError``
    /// and leaves the scenario unchanged when the result is invalid. Returns the scenario.
    fn set<'py>(
        mut slf: PyRefMut<'py, Self>,
        path: &str,
        value: &Bound<'py, PyAny>,
    ) -> PyResult<PyRefMut<'py, Self>> {
        let v = to_toml(path, value)?;
        let mut overrides = slf.overrides.clone();
        overrides.push((path.trim().to_string(), v));
        let next = Self::parse(
            slf.source.clone(),
            slf.stem.clone(),
            slf.text.clone(),
            overrides,
        )?;
        *slf = next;
        Ok(slf)
    }

    /// An independent copy.
    fn copy(&self) -> Self {
        self.clone()
    }

    /// The result name: the file's ``name``, else the file stem.
    #[getter]
    fn name(&self) -> String {
        self.result_name().to_string()
    }

    /// Variant names, in file order (``["default"]`` without ``[[variants]]``).
    #[getter]
    fn variants(&self) -> Vec<String> {
        self.parsed
            .variants
            .iter()
            .map(|v| v.name.clone())
            .collect()
    }

    /// Valid but probably unintended settings (what the command line prints as warnings).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.parsed.warnings.clone()
    }

    /// The scenario text as given.
    #[getter]
    fn toml(&self) -> String {
        self.text.clone()
    }

    /// The overrides set so far, as ``(path, TOML value text)`` pairs.
    #[getter]
    fn overrides(&self) -> Vec<(String, String)> {
        self.overrides
            .iter()
            .map(|(p, v)| (p.clone(), v.to_string()))
            .collect()
    }

    /// Every parameter of a variant, defaults included (``summary.json``'s "parameters").
    #[pyo3(signature = (variant = None))]
    fn parameters<'py>(
        &self,
        py: Python<'py>,
        variant: Option<&str>,
    ) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.variant(variant)?.file)
    }

    /// Number of agents of a variant.
    #[pyo3(signature = (variant = None))]
    fn agents(&self, variant: Option<&str>) -> PyResult<usize> {
        Ok(self.variant(variant)?.file.agent_offsets().len())
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, variants={:?}, overrides={})",
            self.result_name(),
            self.variants(),
            self.overrides.len()
        )
    }

    /// Pickling (Ray ships scenarios to workers): text, overrides and names.
    fn __getstate__(&self) -> (String, String, String, Vec<(String, String)>) {
        (
            self.source.clone(),
            self.stem.clone(),
            self.text.clone(),
            self.overrides(),
        )
    }

    fn __setstate__(
        &mut self,
        state: (String, String, String, Vec<(String, String)>),
    ) -> PyResult<()> {
        let (source, stem, text, set) = state;
        let mut overrides = Vec::new();
        for (p, v) in set {
            let doc: toml::Table = format!("x = {v}")
                .parse()
                .map_err(|e| PyValueError::new_err(format!("bad pickled override {p}: {e}")))?;
            let value = doc.get("x").cloned().unwrap_or(toml::Value::Boolean(false));
            overrides.push((p, value));
        }
        *self = Self::parse(source, stem, text, overrides)?;
        Ok(())
    }

    fn __getnewargs__(&self) -> (String,) {
        (String::new(),)
    }

    #[new]
    #[pyo3(signature = (text = String::new()))]
    fn py_new(text: String) -> PyResult<Self> {
        Self::parse("<scenario>".into(), "scenario".into(), text, Vec::new())
    }
}
