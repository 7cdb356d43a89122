"""Several scenarios flown as one world: their agents stacked as rows of one state matrix.

The cost of a step in numpy hardly depends on the number of rows at these sizes, so
flying k small scenarios together costs about as much as one. The worlds do not interact:
agents of different worlds see neither each other (`Setup.groups`) nor each other's
obstacles (`Setup.obstacle_groups`). Everything but the agents (their references, offsets
and initial states) and the obstacles must be the same, and the batch stops when any
world diverges.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .scenario import References, Setup
from .simulate import Run

_PER_WORLD = {"name", "output_every", "reference", "offsets", "p0", "obstacles", "metrics", "groups",
              "obstacle_groups"}


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.array_equal(a, b)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def combine(setups: list[Setup]) -> Setup:
    """One Setup whose agents are those of `setups`, world by world."""
    first = setups[0]
    for su in setups[1:]:
        for f in dataclasses.fields(Setup):
            if f.name not in _PER_WORLD and not _same(getattr(su, f.name), getattr(first, f.name)):
                raise ValueError(f"independent: batch: {su.name} differs from {first.name} in {f.name}")
    groups = np.concatenate([np.full(su.n_agents, g) for g, su in enumerate(setups)])
    og = np.concatenate([np.full(len(su.obstacles), g, int) for g, su in enumerate(setups)])
    return dataclasses.replace(
        first, name="+".join(su.name for su in setups),
        reference=References.concat([su.reference for su in setups]),
        offsets=np.concatenate([su.offsets for su in setups]),
        p0=np.concatenate([su.p0 for su in setups]),
        obstacles=[o for su in setups for o in su.obstacles], groups=groups, obstacle_groups=og)


def split(run: Run, setups: list[Setup]) -> list[Run]:
    """The batch's Run as one Run per world (its own Setup, its agents' columns)."""
    out, row = [], 0
    for su in setups:
        cols = slice(row, row + su.n_agents)
        out.append(Run(su, {k: (v if k == "t" else v[:, cols]) for k, v in run.steps.items()}, run.status))
        row += su.n_agents
    return out
