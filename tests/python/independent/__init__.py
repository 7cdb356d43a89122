"""An independent numpy implementation of skyform's simulation, for cross-checking.

Written from the paper's equations as docs/model.md reconstructs them and from skyform's
user documentation (docs/scenarios.md, docs/outputs.md, docs/errata.md,
docs/reliability.md, docs/encounters.md for the keep-right rule), without reading
skyform's Rust sources or the transliterated scripts in benches/python. See
docs/crosscheck.md for what it shares with skyform and what it does not.

Structure: every quantity is a numpy array with one row per agent; the whole world is one
stacked state matrix (agents x state columns) advanced by a hand-written classical RK4
with the control held over each step (docs/model.md §9.1). `metrics` computes the numbers
of summary.json from a run's own every-step arrays; `batch` flies several scenarios as one
stacked world; `compare` holds the test-side helpers.
"""

from .scenario import load_scenario, Setup
from .simulate import simulate, Run

__all__ = ["load_scenario", "Setup", "simulate", "Run"]
