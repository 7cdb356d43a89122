"""Type stubs of the compiled module ``skyform._skyform`` (the Rust bindings)."""

from os import PathLike
from typing import Any, ClassVar, Literal, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

__version__: str

Control = Optional[Literal["u", "delta_u", "full", "gamma", "rotors"]]
Observe = Literal["truth", "sensors"]
ArrayLike = npt.ArrayLike

class ScenarioError(ValueError):
    """A scenario that cannot be read or is invalid; the message is the command line's."""

class CommandError(ValueError):
    """An external-control command refused before anything moved (wrong shape, a non-finite
    value, a rotor speed out of range, a command without control=); the world is unchanged."""

class Scenario:
    """A validated scenario: TOML text plus ``--set`` style overrides."""

    def __init__(self, text: str = "") -> None: ...
    @staticmethod
    def load(path: Union[str, PathLike[str]]) -> "Scenario":
        """Reads and validates a scenario file (ScenarioError when invalid, OSError when unreadable)."""
    @staticmethod
    def from_toml(text: str, name: str = "scenario") -> "Scenario":
        """Validates scenario text; ``name`` names it in messages and results."""
    def set(self, path: str, value: Any) -> "Scenario":
        """Sets a dotted path like ``--set PATH=VALUE`` (``"variant:path"`` for one variant),
        validates again, returns the scenario; ScenarioError leaves it unchanged."""
    def copy(self) -> "Scenario": ...
    @property
    def name(self) -> str: ...
    @property
    def variants(self) -> list[str]: ...
    @property
    def warnings(self) -> list[str]: ...
    @property
    def toml(self) -> str: ...
    @property
    def overrides(self) -> list[tuple[str, str]]: ...
    def parameters(self, variant: Optional[str] = None) -> dict[str, Any]:
        """Every parameter of a variant, defaults included (summary.json's "parameters")."""
    def agents(self, variant: Optional[str] = None) -> int: ...

class Run:
    """The result of :func:`run`."""

    @property
    def status(self) -> Literal["completed", "lost", "crashed", "diverged"]: ...
    @property
    def summary(self) -> dict[str, Any]:
        """The dict summary.json holds."""
    @property
    def timeseries(self) -> dict[str, np.ndarray]:
        """The columns of timeseries.csv as numpy arrays."""
    def to_pandas(self) -> Any:
        """The time series as a pandas.DataFrame (needs pandas)."""

def run(scenario: Scenario, variant: Optional[str] = None, threads: Optional[int] = None) -> Run:
    """Runs one variant as ``skyform run`` does (diverging is a result, not an error)."""

class Sim:
    """One world stepped from Python, optionally under external control. With
    ``observe="sensors"`` (needs a ``[sensors]`` section, else ValueError) ``state()`` is
    the vehicles' estimate and ``readings()`` their sensor readings; ``truth()`` is always
    the true state."""

    state_columns: ClassVar[list[str]]
    desired_columns: ClassVar[list[str]]
    command_columns: ClassVar[list[str]]
    reading_columns: ClassVar[list[str]]
    def __init__(
        self,
        scenario: Scenario,
        variant: Optional[str] = None,
        control: Control = None,
        observe: Observe = "truth",
    ) -> None: ...
    def reset(self, seed: Optional[int] = None, initial: Optional[ArrayLike] = None) -> None: ...
    def step(self, n: int = 1, command: Optional[ArrayLike] = None) -> bool: ...
    @property
    def t(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def agents(self) -> int: ...
    @property
    def divergence(self) -> Optional[dict[str, Any]]: ...
    @property
    def observe(self) -> Observe: ...
    def state(self) -> np.ndarray:
        """agents × 12 (state_columns): the truth, or the estimate with observe="sensors"."""
    def truth(self) -> np.ndarray:
        """agents × 12 (state_columns): the true state whatever ``observe``."""
    def readings(self) -> np.ndarray:
        """agents × 11 (reading_columns): IMU specific force (m/s²) and rate (rad/s) in body
        axes, measured position (m), height (m), yaw (rad); NaN for a sensor not configured
        or not reported yet."""
    def desired(self) -> np.ndarray:
        """agents × 6 (desired_columns)."""
    def reference(self) -> np.ndarray:
        """agents × 6: ξ_r (reference with formation offset) at t."""
    def command(self) -> np.ndarray:
        """agents × 7 (command_columns): the command applied over the last step."""

class Batch:
    """W copies of a scenario stepped in one call, in parallel; arrays (W, agents, ...)."""

    state_columns: ClassVar[list[str]]
    desired_columns: ClassVar[list[str]]
    command_columns: ClassVar[list[str]]
    reading_columns: ClassVar[list[str]]
    def __init__(
        self,
        scenario: Scenario,
        worlds: int,
        variant: Optional[str] = None,
        control: Control = None,
        observe: Observe = "truth",
    ) -> None: ...
    def reset(
        self,
        seed: Union[None, int, Sequence[int]] = None,
        worlds: Optional[Sequence[int]] = None,
        initial: Optional[ArrayLike] = None,
    ) -> None: ...
    def step(self, n: int = 1, command: Optional[ArrayLike] = None) -> np.ndarray: ...
    def alive(self) -> np.ndarray: ...
    @property
    def t(self) -> np.ndarray: ...
    @property
    def worlds(self) -> int: ...
    @property
    def agents(self) -> int: ...
    @property
    def dt(self) -> float: ...
    def divergences(self) -> list[Optional[dict[str, Any]]]: ...
    @property
    def observe(self) -> Observe: ...
    def state(self) -> np.ndarray: ...
    def truth(self) -> np.ndarray: ...
    def readings(self) -> np.ndarray: ...
    def desired(self) -> np.ndarray: ...
    def reference(self) -> np.ndarray: ...
    def command(self) -> np.ndarray: ...

def montecarlo_plan(scenario: Scenario, samples: Optional[int] = None, seed: Optional[int] = None) -> tuple[int, int, list[tuple[str, list[str]]]]:
    """Seed, sample count and per variant (name, samples.csv columns); ScenarioError as the CLI refuses."""
def montecarlo_rows(
    scenario: Scenario,
    indices: Sequence[int],
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
) -> list[list[dict[str, Any]]]:
    """The samples.csv rows of the given sample indices, per variant."""
