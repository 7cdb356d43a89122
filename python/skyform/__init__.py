"""skyform: quadrotor formations with predefined-time sliding-mode control, from Python.

The simulation is the Rust core of the ``skyform`` command line (the same laws, the same
numbers); this package translates. Start with::

    import skyform
    scenario = skyform.Scenario.load("scenarios/paper-4.1-ptsmc.toml")
    scenario.set("controller.filter.omega", 80)
    run = skyform.run(scenario)
    run.summary["agents"][0]["position"]   # summary.json as a dict
    run.timeseries["ez"]                   # timeseries.csv columns as numpy arrays

Stepping from Python: :class:`Sim` (one world) and :class:`Batch` (W worlds in one call).
Monte Carlo: :func:`montecarlo` (local threads or a Ray cluster). Environments:
``import skyform.envs`` (Gymnasium ``skyform/Tracking-v0``, PettingZoo
``skyform.envs.formation_v0``). See docs/python.md.
"""

from ._skyform import Batch, CommandError, Run, Scenario, ScenarioError, Sim, __version__, run
from .montecarlo import montecarlo

__all__ = [
    "Batch",
    "CommandError",
    "Run",
    "Scenario",
    "ScenarioError",
    "Sim",
    "__version__",
    "montecarlo",
    "run",
]
