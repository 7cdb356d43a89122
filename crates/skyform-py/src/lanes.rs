//! `skyform.Sim` and `skyform.Batch`: worlds stepped from Python, optionally under
//! external control. A [`Lane`] is one world; `Sim` holds one, `Batch` W of them stepped
//! in one call, in parallel.

use crate::convert::{array, floats, json};
use crate::scenario::PyScenario;
use crate::CommandError;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;
use skyform::math::Vec3;
use skyform::plant::{Kinematics, PlantModel};
use skyform::scenario::ScenarioFile;
use skyform::sim::{Divergence, External, World};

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

/// What Python supplies each step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Control {
    /// Nothing: the scenario's own control chain.
    Chain,
    /// U (agents × 3), inner loops kept.
    U,
    /// A correction δ added to the chain's U (agents × 3).
    DeltaU,
    /// Thrust and τ (agents × 4).
    Full,
    /// The planner's Γ (agents × 3).
    Gamma,
    /// Rotor speed commands (agents × 4, rad/s) on the rotor-speed model.
    Rotors,
}

impl Control {
    fn parse(s: Option<&str>) -> PyResult<Self> {
        match s {
            None => Ok(Self::Chain),
            Some("u") => Ok(Self::U),
            Some("delta_u") => Ok(Self::DeltaU),
            Some("full") => Ok(Self::Full),
            Some("gamma") => Ok(Self::Gamma),
            Some("rotors") => Ok(Self::Rotors),
            Some(o) => Err(PyValueError::new_err(format!(
                "control={o:?}: allowed None, \"u\", \"delta_u\", \"full\", \"gamma\" or \
                 \"rotors\""
            ))),
        }
    }

    fn width(self) -> usize {
        match self {
            Self::Chain => 0,
            Self::U | Self::DeltaU | Self::Gamma => 3,
            Self::Full | Self::Rotors => 4,
        }
    }

    fn command(self, c: &[f64]) -> External {
        let v = Vec3::new(c[0], c[1], c[2]);
        match self {
            Self::U => External::SetU(v),
            Self::DeltaU | Self::Chain => External::AddU(v),
            Self::Gamma => External::Gamma(v),
            Self::Full => External::Full {
                thrust: c[0],
                tau: Vec3::new(c[1], c[2], c[3]),
            },
            Self::Rotors => External::Rotors([c[0], c[1], c[2], c[3]]),
        }
    }
}

/// One world and how it ended, if it did.
struct Lane {
    world: World,
    divergence: Option<Divergence>,
}

impl Lane {
    /// The world of `file` at t = 0 with `seed` (else the file's) and `initial`
    /// kinematics per agent (12 numbers each; else the file's).
    fn new(file: &ScenarioFile, seed: Option<u64>, initial: Option<&[f64]>) -> Self {
        let mut file = file.clone();
        if let Some(s) = seed {
            file.seed = s;
        }
        let mut setup = file.world_setup();
        if let Some(init) = initial {
            for (a, k) in setup.agents.iter_mut().zip(init.chunks_exact(12)) {
                a.initial = Kinematics {
                    position: Vec3::new(k[0], k[1], k[2]),
                    velocity: Vec3::new(k[3], k[4], k[5]),
                    attitude: Vec3::new(k[6], k[7], k[8]),
                    attitude_rate: Vec3::new(k[9], k[10], k[11]),
                };
            }
        }
        Self {
            world: World::new(setup),
            divergence: None,
        }
    }

    /// `n` steps; stops at a divergence.
    fn step(&mut self, n: u64) {
        for _ in 0..n {
            if self.divergence.is_some() {
                return;
            }
            match self.world.evaluate() {
                Ok(()) => self.world.advance(),
                Err(d) => self.divergence = Some(d),
            }
        }
    }

    fn state(&self, out: &mut Vec<f64>) {
        for i in 0..self.world.agents() {
            let k = self.world.kinematics(i);
            for v in [k.position, k.velocity, k.attitude, k.attitude_rate] {
                out.extend_from_slice(v.as_slice());
            }
        }
    }

    fn desired(&self, out: &mut Vec<f64>) {
        for i in 0..self.world.agents() {
            let (p, v) = self.world.desired(i);
            out.extend_from_slice(p.as_slice());
            out.extend_from_slice(v.as_slice());
        }
    }

    fn reference(&self, out: &mut Vec<f64>) {
        let t = self.world.time();
        for a in &self.world.setup().agents {
            let r = a.reference_at(t);
            out.extend_from_slice(r.p.as_slice());
            out.extend_from_slice(r.v.as_slice());
        }
    }

    fn command(&self, out: &mut Vec<f64>) {
        for s in self.world.samples() {
            out.extend_from_slice(s.u.as_slice());
            out.push(s.thrust);
            out.extend_from_slice(s.tau.as_slice());
        }
    }
}

/// Checks a command array of `lanes` × agents × width (Sim: no leading axis); rotor
/// speeds must lie in the vehicle's [ω_min, ω_max].
fn commands(
    v: &Bound<'_, PyAny>,
    control: Control,
    lanes: Option<usize>,
    agents: usize,
    file: &ScenarioFile,
) -> PyResult<Vec<Vec<External>>> {
    if control == Control::Chain {
        return Err(CommandError::new_err(
            "command given, but this simulation was made without control=; pass \
             control=\"u\", \"delta_u\", \"full\", \"gamma\" or \"rotors\"",
        ));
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
    if control == Control::Rotors {
        let r = &file.vehicle.rotors;
        let (lo, hi) = (r.min_speed, r.max_speed);
        if let Some(k) = data.iter().position(|x| !(lo..=hi).contains(x)) {
            return Err(CommandError::new_err(format!(
                "command: element {k} (flat index) is {} rad/s; rotor speeds must lie in \
                 [{lo}, {hi}] (vehicle.rotors.min_speed, max_speed)",
                data[k]
            )));
        }
    }
    Ok(data
        .chunks_exact(agents * w)
        .map(|lane| lane.chunks_exact(w).map(|c| control.command(c)).collect())
        .collect())
}

/// Refuses a control the scenario cannot take (Γ without a planner, rotor speeds on a
/// plant without them).
fn check_control(file: &ScenarioFile, control: Control) -> PyResult<()> {
    if control == Control::Gamma && file.planner.is_none() {
        return Err(PyValueError::new_err(
            "control=\"gamma\" overrides the planner's Γ, but the scenario has no [planner]",
        ));
    }
    if control == Control::Rotors && file.vehicle.model != PlantModel::RotorSpeed {
        return Err(PyValueError::new_err(format!(
            "control=\"rotors\" commands rotor speeds, but vehicle.model is {:?}; allowed \
             only with vehicle.model = \"rotor-speed\" (e.g. a vehicle.preset)",
            file.vehicle.model
        )));
    }
    Ok(())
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
/// ``Sim(scenario, variant=None, control=None)``; ``control``: ``None`` (the scenario's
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
    lane: Lane,
}

#[pymethods]
impl PySim {
    #[new]
    #[pyo3(signature = (scenario, variant = None, control = None))]
    fn new(scenario: &PyScenario, variant: Option<&str>, control: Option<&str>) -> PyResult<Self> {
        let file = scenario.file(variant)?;
        let control = Control::parse(control)?;
        check_control(&file, control)?;
        let lane = Lane::new(&file, None, None);
        Ok(Self {
            file,
            control,
            lane,
        })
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

    /// The state at ``t``: agents × 12 (``state_columns``: position m, velocity m/s,
    /// roll/pitch/yaw rad, their rates rad/s).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let mut out = Vec::with_capacity(self.agents() * 12);
        self.lane.state(&mut out);
        array(py, out, &[self.agents(), 12])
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
/// ``Batch(scenario, worlds, variant=None, control=None)``: arrays are shaped
/// (worlds, agents, ...); ``control`` as for :class:`Sim`.
#[pyclass(name = "Batch", module = "skyform")]
pub struct PyBatch {
    file: ScenarioFile,
    control: Control,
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
    #[pyo3(signature = (scenario, worlds, variant = None, control = None))]
    fn new(
        scenario: &PyScenario,
        worlds: usize,
        variant: Option<&str>,
        control: Option<&str>,
    ) -> PyResult<Self> {
        if worlds == 0 || worlds > 1 << 20 {
            return Err(PyValueError::new_err(format!(
                "worlds={worlds}: allowed 1 to {}",
                1 << 20
            )));
        }
        let file = scenario.file(variant)?;
        let control = Control::parse(control)?;
        check_control(&file, control)?;
        let agents = file.agent_offsets().len();
        let lanes = (0..worlds).map(|_| Lane::new(&file, None, None)).collect();
        Ok(Self {
            file,
            control,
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

    /// (worlds, agents, 12): see :meth:`Sim.state`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.gather(py, 12, Lane::state)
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
