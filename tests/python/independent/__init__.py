"""An independent numpy implementation of skyform's simulation, for cross-checking.

Written from shared/spec/ALGORITHM.md, the paper and skyform's user documentation
(README.md, docs/scenarios.md, docs/outputs.md, docs/errata.md, docs/reliability.md),
without reading skyform's Rust sources or the transliterated scripts in benches/python.
See docs/crosscheck.md for what it shares with skyform and what it does not.

Structure: every quantity is a numpy array with one row per agent; the whole world is one
stacked state matrix (agents x state columns) advanced by a hand-written classical RK4
with the control held over each step (spec §9).
"""

from .scenario import load_scenario, Setup
from .simulate import simulate

__all__ = ["load_scenario", "Setup", "simulate"]
