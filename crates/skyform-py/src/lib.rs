//! `skyform._skyform`: the Python bindings of skyform. This crate only translates between
//! Python and the core crate (`skyform`): scenarios, runs, stepping worlds, Monte Carlo
//! samples. Every law, draw and number is the core's; every input from Python is checked
//! here and refused with an exception, so no panic reaches Python.

mod convert;
mod lanes;
mod montecarlo;
mod run;
mod scenario;

use pyo3::prelude::*;

pyo3::create_exception!(
    _skyform,
    ScenarioError,
    pyo3::exceptions::PyValueError,
    "A scenario that cannot be read or is invalid; the message is the command line's."
);

pyo3::create_exception!(
    _skyform,
    CommandError,
    pyo3::exceptions::PyValueError,
    "An external-control command refused before anything moved (wrong shape, a non-finite \
     value, a rotor speed out of range, a command without control=); the world is unchanged."
);

#[pymodule]
fn _skyform(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("CommandError", m.py().get_type::<CommandError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<run::PyRun>()?;
    m.add_class::<lanes::PySim>()?;
    m.add_class::<lanes::PyBatch>()?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo::montecarlo_plan, m)?)?;
    m.add_function(wrap_pyfunction!(montecarlo::montecarlo_rows, m)?)?;
    Ok(())
}
