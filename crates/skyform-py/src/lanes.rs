//! `skyform.Sim` and `skyform.Batch`: worlds stepped from Python, optionally under
//! external control and observing the sensors (the core's `sim::stepped`). A lane is one world; `Sim` holds one,
//! `Batch` W of them stepped in one call, in parallel. This module only translates arrays
//! and errors.

use crate::convert::{array, floats, json};
use crate::scenario::PyScenario;
use crate::CommandError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use skyform::scenario::ScenarioFile;
use skyform::sim::stepped::{
    reading_columns, Control, ControlError, Observe, ObserveError, Stepped as Lane, READINGS,
};
use skyform::sim::{Divergence, External};

/// Names of the columns of `state()`.
const STATE_COLUMNS: [&str; 12] = [
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "roll",
    "pitch",
    "yaw",
    "roll_rate",
    "pitch_rate",
    "yaw_rate",
];
/// Names of the columns of `desired()`.
const DESIRED_COLUMNS: [&str; 6] = ["xd", "yd", "zd", "vxd", "vyd", "vzd"];
/// Names of the columns of `command()`.
const COMMAND_COLUMNS: [&str; 7] = [
    "ux",
    "uy",
    "uz",
    "thrust",
    "tau_roll",
    "tau_pitch",
    "tau_yaw",
];

/// A control error as the Python exception it raises: a bad command is a
/// `CommandError`, a bad control or scenario a `ValueError`.
fn py_err(e: ControlError) -> PyErr {
    match e {
        ControlError::NoControl | ControlError::RotorSpeed { .. } => {
            CommandError::new_err(e.to_string())
        }
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Checks a command array of `lanes` × agents × width (Sim: no leading axis) and turns it
/// into one list of commands per world.
fn commands(
    v: &Bound<'_, PyAny>,
    control: Control,
    lanes: Option<usize>,
    agents: usize,
    file: &ScenarioFile,
) -> PyResult<Vec<Vec<External>>> {
    if control == Control::Chain {
        return Err(py_err(ControlError::NoControl));
    }
    let w = control.width();
    let py = v.py();
    let (data, shape) = floats(v, "command").map_err(|e| {
        if e.is_instance_of::<PyValueError>(py) {
            CommandError::new_err(e.value(py).to_string())
        } else {
            e
        }
    })?;
    let want: Vec<usize> = lanes.into_iter().chain([agents, w]).collect();
    if shape != want {
        return Err(CommandError::new_err(format!(
            "command has shape {shape:?}; expected {want:?} ({}agents × {w})",
            if lanes.is_some() { "worlds × " } else { "" }
        )));
    }
    control.commands(&data, agents, file).map_err(py_err)
}

/// The control named by `control`, refused if the scenario cannot take it.
fn control_for(file: &ScenarioFile, control: Option<&str>) -> PyResult<Control> {
    let c = Control::parse(control).map_err(py_err)?;
    c.check(file).map_err(py_err)?;
    Ok(c)
}

/// The observation named by `observe`, refused (`ValueError`) if the scenario cannot
/// give it.
fn observe_for(file: &ScenarioFile, observe: &str) -> PyResult<Observe> {
    let err = |e: ObserveError| PyValueError::new_err(e.to_string());
    let o = Observe::parse(observe).map_err(err)?;
    o.check(file).map_err(err)?;
    Ok(o)
}

/// The Python name of an observation.
fn observe_name(o: Observe) -> &'static str {
    match o {
        Observe::Truth => "truth",
        Observe::Sensors => "sensors",
    }
}

fn seed(v: Option<i128>) -> PyResult<Option<u64>> {
    v.map(|s| {
        u64::try_from(s).map_err(|_| {
            PyValueError::new_err(format!("seed={s}: allowed an integer in [0, 2^64 - 1]"))
        })
    })
    .transpose()
}

fn divergence<'py>(py: Python<'py>, d: &Option<Divergence>) -> PyResult<Option<Bound<'py, PyAny>>> {
    d.as_ref().map(|d| json(py, d)).transpose()
}

/// One world stepped from Python.
///
/// ``Sim(scenario, variant=None, control=None, observe="truth")``; ``observe``:
/// ``"truth"`` (``state()`` is the true state) or ``"sensors"`` (``state()`` is what each
/// vehicle's controllers read, its ``[estimation]`` estimate, the truth with
/// ``kind = "truth"``; ``readings()`` its last sensor readings; ``truth()`` still gives
/// the true state for evaluation; needs a ``[sensors]`` section, else ``ValueError``).
/// ``control``: ``None`` (the scenario's
/// own controller), ``"u"`` (Python gives U, agents × 3, m/s²; thrust/attitude extraction,
/// command filter and attitude loop kept), ``"delta_u"`` (a correction added to the
/// controller's U, agents × 3), ``"full"`` (thrust N and τ rad/s², agents × 4),
/// ``"gamma"`` (the planner's Γ, agents × 3, m/s²; needs a ``[planner]``) or ``"rotors"``
/// (rotor speed commands ω_c,1..4 in rad/s, agents × 4, within
/// ``vehicle.rotors.min_speed``/``max_speed``; needs ``vehicle.model = "rotor-speed"``,
/// e.g. a ``vehicle.preset``; the motor lag still acts). A bad command (shape,
/// non-finite value, rotor speed out of range) raises :class:`CommandError` (a
/// ``ValueError``), one that is not an array of numbers ``TypeError``, with a message;
/// nothing changes.
#[pyclass(name = "Sim", module = "skyform")]
pub struct PySim {
    file: ScenarioFile,
    control: Control,
    observe: Observe,
    lane: Lane,
}

#[pymethods]
impl PySim {
    #[new]
    #[pyo3(signature = (scenario, variant = None, control = None, observe = "truth"))]
    fn new(
        scenario: &PyScenario,
        variant: Option<&str>,
        control: Option<&str>,
        observe: &str,
    ) -> PyResult<Self> {
        let file = scenario.file(variant)?;
        let control = control_for(&file, control)?;
        let observe = observe_for(&file, observe)?;
        let lane = Lane::new(&file, None, None);
        Ok(Self {
            file,
            control,
            observe,
            lane,
        })
    }

    /// ``"truth"`` or ``"sensors"``: what ``state()`` returns.
    #[getter]
    fn observe(&self) -> &'static str {
        observe_name(self.observe)
    }

    /// Back to t = 0. ``seed`` replaces the scenario's seed (gusts); ``initial``
    /// (agents × 12, the ``state_columns``, SI units and radians) replaces the initial
    /// state. Any external command is cleared.
    #[pyo3(signature = (seed = None, initial = None))]
    fn reset(&mut self, seed: Option<i128>, initial: Option<&Bound<'_, PyAny>>) -> PyResult<()> {
        let init = match initial {
            None => None,
            Some(v) => {
                let (data, shape) = floats(v, "initial")?;
                let want = vec![self.agents(), 12];
                if shape != want {
                    return Err(PyValueError::new_err(format!(
                        "initial has shape {shape:?}; expected {want:?} (agents × 12)"
                    )));
                }
                Some(data)
            }
        };
        self.lane = Lane::new(&self.file, self::seed(seed)?, init.as_deref());
        Ok(())
    }

    /// Advances ``n`` steps of dt. ``command`` (with ``control=``) holds for these steps
    /// and after them until replaced. Returns ``False`` once the world has diverged
    /// (see ``divergence``); a diverged world does not move until ``reset``.
    #[pyo3(signature = (n = 1, command = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        n: u64,
        command: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<bool> {
        if let Some(c) = command {
            let mut c = commands(c, self.control, None, self.agents(), &self.file)?;
            self.lane
                .world
                .set_external(c.remove(0))
                .map_err(|n| PyRuntimeError::new_err(format!("expected {n} commands")))?;
        }
        let lane = &mut self.lane;
        py.detach(|| lane.step(n));
        Ok(self.lane.divergence.is_none())
    }

    /// Time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.lane.world.time()
    }

    /// Steps taken since the reset.
    #[getter]
    fn steps(&self) -> u64 {
        self.lane.world.steps()
    }

    /// Step dt (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.file.simulation.dt
    }

    /// Number of agents.
    #[getter]
    fn agents(&self) -> usize {
        self.lane.world.agents()
    }

    /// What diverged (dict with t, agent, quantity, value) or ``None``.
    #[getter]
    fn divergence<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        divergence(py, &self.lane.divergence)
    }

    /// Names of the columns of ``state()``.
    #[classattr]
    fn state_columns() -> Vec<&'static str> {
        STATE_COLUMNS.to_vec()
    }

    /// Names of the columns of ``desired()``.
    #[classattr]
    fn desired_columns() -> Vec<&'static str> {
        DESIRED_COLUMNS.to_vec()
    }

    /// Names of the columns of ``command()``.
    #[classattr]
    fn command_columns() -> Vec<&'static str> {
        COMMAND_COLUMNS.to_vec()
    }

    /// Names of the columns of ``readings()``.
    #[classattr]
    fn reading_columns() -> Vec<&'static str> {
        reading_columns().to_vec()
    }

    /// The observed state at ``t``: agents × 12 (``state_columns``: position m, velocity
    /// m/s, roll/pitch/yaw rad, their rates rad/s): the truth, or with
    /// ``observe="sensors"`` the estimate the vehicle's controllers read.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * 12);
        self.lane.observed(self.observe, &mut out);
        array(py, out, &[self.agents(), 12])
    }

    /// The true state at ``t`` whatever ``observe``: agents × 12 (``state_columns``).
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * 12);
        self.lane.state(&mut out);
        array(py, out, &[self.agents(), 12])
    }

    /// The last sensor readings at ``t``: agents × 11 (``reading_columns``): IMU specific
    /// force ``imu_ax..az`` (m/s², body axes) and rate ``imu_gx..gz`` (rad/s, body axes)
    /// of the last IMU sample; the last measured position ``pos_x..z_meas`` (m), height
    /// ``alt_meas`` (m) and yaw ``yaw_meas`` (rad) that arrived (after the sensor's
    /// latency). NaN for a sensor not configured or not reported yet.
    fn readings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * READINGS);
        self.lane.readings(&mut out);
        array(py, out, &[self.agents(), READINGS])
    }

    /// ξ_d at ``t``: agents × 6 (``desired_columns``): the planner's state with a planner,
    /// the reference without one.
    fn desired<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * 6);
        self.lane.desired(&mut out);
        array(py, out, &[self.agents(), 6])
    }

    /// ξ_r at ``t`` (each agent's reference with its formation offset): agents × 6, the
    /// ``desired_columns`` order (position m, velocity m/s).
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * 6);
        self.lane.reference(&mut out);
        array(py, out, &[self.agents(), 6])
    }

    /// The command applied over the last step: agents × 7 (``command_columns``: U m/s²,
    /// thrust N, τ rad/s²); zeros before the first step. Under ``control="rotors"``
    /// thrust is Σ k_η ω_c² and τ is J⁻¹ M_B (body axes) of the commanded speeds.
    fn command<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * 7);
        self.lane.command(&mut out);
        array(py, out, &[self.agents(), 7])
    }
}

/// W independent copies of one scenario stepped in one call, in parallel.
///
/// ``Batch(scenario, worlds, variant=None, control=None, observe="truth")``: arrays are
/// shaped (worlds, agents, ...); ``control`` and ``observe`` as for :class:`Sim`.
#[pyclass(name = "Batch", module = "skyform")]
pub struct PyBatch {
    file: ScenarioFile,
    control: Control,
    observe: Observe,
    lanes: Vec<Lane>,
    agents: usize,
}

impl PyBatch {
    fn gather<'py>(
        &self,
        py: Python<'py>,
        width: usize,
        f: impl Fn(&Lane, &mut Vec<f64>),
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.lanes.len() * self.agents * width);
        for l in &self.lanes {
            f(l, &mut out);
        }
        array(py, out, &[self.lanes.len(), self.agents, width])
    }

    fn selected(&self, worlds: Option<Vec<usize>>) -> PyResult<Vec<usize>> {
        let w = worlds.unwrap_or_else(|| (0..self.lanes.len()).collect());
        if let Some(bad) = w.iter().find(|&&i| i >= self.lanes.len()) {
            return Err(PyValueError::new_err(format!(
                "world {bad}: allowed 0 to {}",
                self.lanes.len() - 1
            )));
        }
        Ok(w)
    }
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(signature = (scenario, worlds, variant = None, control = None, observe = "truth"))]
    fn new(
        scenario: &PyScenario,
        worlds: usize,
        variant: Option<&str>,
        control: Option<&str>,
        observe: &str,
    ) -> PyResult<Self> {
        if worlds == 0 || worlds > 1 << 20 {
            return Err(PyValueError::new_err(format!(
                "worlds={worlds}: allowed 1 to {}",
                1 << 20
            )));
        }
        let file = scenario.file(variant)?;
        let control = control_for(&file, control)?;
        let observe = observe_for(&file, observe)?;
        let agents = file.agent_offsets().len();
        let lanes = (0..worlds).map(|_| Lane::new(&file, None, None)).collect();
        Ok(Self {
            file,
            control,
            observe,
            lanes,
            agents,
        })
    }

    /// Resets the listed ``worlds`` (default all) to t = 0. ``seed``: an int (world k of
    /// the list gets seed + k) or one int per listed world; ``initial``: (listed worlds,
    /// agents, 12). Their external commands are cleared.
    #[pyo3(signature = (seed = None, worlds = None, initial = None))]
    fn reset(
        &mut self,
        seed: Option<&Bound<'_, PyAny>>,
        worlds: Option<Vec<usize>>,
        initial: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let w = self.selected(worlds)?;
        let seeds: Vec<Option<u64>> = match seed {
            None => vec![None; w.len()],
            Some(s) => match s.extract::<i128>() {
                Ok(s0) => (0..w.len())
                    .map(|k| self::seed(Some(s0 + k as i128)))
                    .collect::<PyResult<_>>()?,
                Err(_) => {
                    let list: Vec<i128> = s.extract().map_err(|_| {
                        PyValueError::new_err("seed: allowed None, an int, or a list of ints")
                    })?;
                    if list.len() != w.len() {
                        return Err(PyValueError::new_err(format!(
                            "seed has {} entries for {} worlds",
                            list.len(),
                            w.len()
                        )));
                    }
                    list.into_iter()
                        .map(|s| self::seed(Some(s)))
                        .collect::<PyResult<_>>()?
                }
            },
        };
        let init = match initial {
            None => None,
            Some(v) => {
                let (data, shape) = floats(v, "initial")?;
                let want = vec![w.len(), self.agents, 12];
                if shape != want {
                    return Err(PyValueError::new_err(format!(
                        "initial has shape {shape:?}; expected {want:?} (worlds × agents × 12)"
                    )));
                }
                Some(data)
            }
        };
        for (k, &i) in w.iter().enumerate() {
            let x = init
                .as_ref()
                .map(|d| &d[k * self.agents * 12..(k + 1) * self.agents * 12]);
            self.lanes[i] = Lane::new(&self.file, seeds[k], x);
        }
        Ok(())
    }

    /// Advances every world that has not diverged by ``n`` steps, in parallel. ``command``
    /// (with ``control=``): (worlds, agents, 3 or 4). Returns a bool array: not diverged.
    #[pyo3(signature = (n = 1, command = None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        n: u64,
        command: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        if let Some(c) = command {
            let c = commands(
                c,
                self.control,
                Some(self.lanes.len()),
                self.agents,
                &self.file,
            )?;
            for (l, c) in self.lanes.iter_mut().zip(c) {
                l.world
                    .set_external(c)
                    .map_err(|n| PyRuntimeError::new_err(format!("expected {n} commands")))?;
            }
        }
        let lanes = &mut self.lanes;
        py.detach(|| lanes.par_iter_mut().for_each(|l| l.step(n)));
        self.alive(py)
    }

    /// Bool array (worlds,): not diverged.
    fn alive<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<bool> = self.lanes.iter().map(|l| l.divergence.is_none()).collect();
        Ok(numpy::PyArray1::from_vec(py, v).into_any())
    }

    /// Time of each world (s), shape (worlds,).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v: Vec<f64> = self.lanes.iter().map(|l| l.world.time()).collect();
        array(py, v, &[self.lanes.len()])
    }

    /// Number of worlds.
    #[getter]
    fn worlds(&self) -> usize {
        self.lanes.len()
    }

    /// Agents per world.
    #[getter]
    fn agents(&self) -> usize {
        self.agents
    }

    /// Step dt (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.file.simulation.dt
    }

    /// Per world: what diverged (dict) or ``None``.
    fn divergences<'py>(&self, py: Python<'py>) -> PyResult<Vec<Option<Bound<'py, PyAny>>>> {
        self.lanes
            .iter()
            .map(|l| divergence(py, &l.divergence))
            .collect()
    }

    /// Names of the last axis of ``state()``.
    #[classattr]
    fn state_columns() -> Vec<&'static str> {
        STATE_COLUMNS.to_vec()
    }

    /// Names of the last axis of ``desired()``.
    #[classattr]
    fn desired_columns() -> Vec<&'static str> {
        DESIRED_COLUMNS.to_vec()
    }

    /// Names of the last axis of ``command()``.
    #[classattr]
    fn command_columns() -> Vec<&'static str> {
        COMMAND_COLUMNS.to_vec()
    }

    /// Names of the last axis of ``readings()``.
    #[classattr]
    fn reading_columns() -> Vec<&'static str> {
        reading_columns().to_vec()
    }

    /// ``"truth"`` or ``"sensors"``: what ``state()`` returns.
    #[getter]
    fn observe(&self) -> &'static str {
        observe_name(self.observe)
    }

    /// (worlds, agents, 12): see :meth:`Sim.state`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let o = self.observe;
        self.gather(py, 12, |l, out| l.observed(o, out))
    }

    /// (worlds, agents, 12): see :meth:`Sim.truth`.
    fn truth<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.gather(py, 12, Lane::state)
    }

    /// (worlds, agents, 11): see :meth:`Sim.readings`.
    fn readings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.gather(py, READINGS, Lane::readings)
    }

    /// (worlds, agents, 6): see :meth:`Sim.desired`.
    fn desired<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.gather(py, 6, Lane::desired)
    }

    /// (worlds, agents, 6): see :meth:`Sim.reference`.
    fn reference<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.gather(py, 6, Lane::reference)
    }

    /// (worlds, agents, 7): see :meth:`Sim.command`.
    fn command<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.gather(py, 7, Lane::command)
    }
}
