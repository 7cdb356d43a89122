"""``formation_v0``: the §4.3 formation with obstacles as a PettingZoo parallel environment.

Skyform's, not the paper's. Agents are the quadrotors (``quad_0`` the leader). Each env
step holds the actions for ``control_steps`` simulation steps of dt (default 100 × 1 ms).

- action per agent: Box([-1, 1]³), by default (``action="gamma"``) scaled by
  ``max_gamma`` (m/s²) into the planner's Γ (eq 16) for that quadrotor: its plan
  accelerates by the action instead of by the APF's attraction, repulsion and virtual
  forces, and skyform's PTSMC (with the RBF estimator) tracks that plan. With
  ``action="delta_u"`` the action is scaled by ``max_correction`` (m/s²) into a correction
  of the position-loop command instead, U = U_PTSMC + δ, and the APF plans as usual.
- observation per agent (float32): its own tracking error P − ξ_d, velocity error, attitude
  and rates (12); then, for each other agent in agent order, its relative position if it is
  within the planner's repulsion range R_ς, else zeros (3 each); then, for each obstacle in
  file order, the relative centre and radius if its surface is within R_ς, else zeros (4
  each). With ``observe="sensors"`` (the scenario needs a ``[sensors]`` section) every P,
  Ṗ and attitude in it is the vehicles' estimate (``[estimation]``, what their controllers
  read; :meth:`skyform.Sim.state`), not the truth.
- reward per agent: −(‖P − ξ_r‖ + ``effort_weight``·‖a‖): its true distance from its
  place in the formation (the reference with its offset) plus the scaled action's size.
- terminations: all agents when the simulation diverges; truncations after
  ``episode_seconds``.

The default scenario is the shipped ``scenarios/paper-4.3.toml`` (a test checks that this
copy's parameters equal the file's).
"""

from __future__ import annotations

import functools
from typing import Any, Optional

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

import skyform

PAPER_4_3 = """# Paper §4.3: a three-quadrotor formation through three spherical obstacles.
# Leader reference [0, t, t]; followers offset by ±60 m in x; RBF-PTSMC with the §4.2
# disturbance; APF planner with the virtual force (robust default: the `head-on` rule).
name = "paper-4.3"
description = "§4.3 formation with obstacles, robust defaults (head-on virtual-force rule)"

[simulation]
dt = 0.001
duration = 200.0
output_every = 100

[reference]
kind = "line"
start = [0.0, 0.0, 0.0]
velocity = [0.0, 1.0, 1.0]

[formation]
# follower 1 = leader + [60, 0, 0], follower 2 = leader - [60, 0, 0]
offsets = [[60.0, 0.0, 0.0], [-60.0, 0.0, 0.0]]

[planner]
c1 = 1.0
c2 = 2.0
k_rep = 50.0
range = 5.0

[planner.virtual_force]
enabled = true
rule = "head-on"
alpha_deg = 10.0
beta_deg = 10.0

[[obstacles]]
center = [0.0, 80.0, 80.0]
radius = 50.0

[[obstacles]]
center = [60.0, 120.0, 120.0]
radius = 50.0

[[obstacles]]
center = [-60.0, 120.0, 120.0]
radius = 50.0

[controller.estimator]
kind = "rbf"

[[disturbance]]
kind = "constant"
value = 1.0

[[disturbance]]
kind = "sine"
amplitude = 0.5
frequency = 1.0

[metrics]
stuck_time = 10.0

# Bodies pass through each other here, as in the paper (collisions are ours: docs/scenarios.md).
[collisions]
enabled = false
"""


def parallel_env(**kwargs) -> "FormationEnv":
    """The formation env (PettingZoo's ``parallel_env()`` convention)."""
    return FormationEnv(**kwargs)


class FormationEnv(ParallelEnv):
    """See the module docs."""

    metadata = {"render_modes": [], "name": "skyform_formation_v0", "is_parallelizable": True}

    def __init__(self, scenario=None, action="gamma", max_gamma=5.0, max_correction=2.0,
                 effort_weight=0.01, control_steps=100, episode_seconds=20.0, observe="truth",
                 render_mode=None):
        if render_mode is not None:
            raise ValueError("formation_v0 has no render modes")
        if scenario is None:
            scenario = skyform.Scenario.from_toml(PAPER_4_3, name="paper-4.3")
        elif not isinstance(scenario, skyform.Scenario):
            scenario = skyform.Scenario.load(scenario)
        if action not in ("gamma", "delta_u"):
            raise ValueError(f"action={action!r}: allowed \"gamma\" or \"delta_u\"")
        for name, v in [("max_gamma", max_gamma), ("max_correction", max_correction),
                        ("episode_seconds", episode_seconds)]:
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v}: allowed a finite number > 0")
        if not (np.isfinite(effort_weight) and effort_weight >= 0):
            raise ValueError(f"effort_weight={effort_weight}: allowed a finite number >= 0")
        if int(control_steps) != control_steps or control_steps < 1:
            raise ValueError(f"control_steps={control_steps}: allowed an integer >= 1")
        self.scenario = scenario
        params = scenario.parameters()
        self.n = scenario.agents()
        planner = params.get("planner")
        self.range = float(planner["range"]) if planner else 5.0
        self.obstacles = [(np.array(o["center"], float), float(o["radius"])) for o in params["obstacles"]]
        self.action = action
        self.scale = float(max_gamma if action == "gamma" else max_correction)
        self.effort_weight = float(effort_weight)
        self.control_steps = int(control_steps)
        self.max_steps = max(1, int(round(episode_seconds / (params["simulation"]["dt"] * control_steps))))
        self.possible_agents = [f"quad_{i}" for i in range(self.n)]
        self.agents = []
        self.render_mode = None
        self._dim = 12 + 3 * (self.n - 1) + 4 * len(self.obstacles)
        self.sim = skyform.Sim(scenario, control=action, observe=observe)
        self._steps = 0

    @functools.lru_cache(maxsize=None)
    def observation_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-np.inf, np.inf, (self._dim,), np.float32)

    @functools.lru_cache(maxsize=None)
    def action_space(self, agent: str) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (3,), np.float32)

    def _observe(self) -> dict[str, np.ndarray]:
        s, d = self.sim.state(), self.sim.desired()
        out = {}
        for i, name in enumerate(self.possible_agents):
            p = s[i, :3]
            parts = [s[i, 0:3] - d[i, 0:3], s[i, 3:6] - d[i, 3:6], s[i, 6:12]]
            for j in range(self.n):
                if j != i:
                    rel = s[j, :3] - p
                    parts.append(rel if np.sqrt(np.sum(rel * rel)) < self.range else np.zeros(3))
            for c, r in self.obstacles:
                rel = c - p
                near = np.sqrt(np.sum(rel * rel)) - r < self.range
                parts.append(np.append(rel, r) if near else np.zeros(4))
            obs = np.concatenate(parts)
            out[name] = np.nan_to_num(obs, nan=0.0, posinf=1e30, neginf=-1e30).astype(np.float32)
        return out

    def reset(self, seed: Optional[int] = None, options: Optional[dict] = None):
        self.sim.reset(seed=seed)
        self.agents = list(self.possible_agents)
        self._steps = 0
        return self._observe(), {a: {} for a in self.agents}

    def step(self, actions: dict[str, Any]):
        delta = np.zeros((self.n, 3))
        for i, name in enumerate(self.possible_agents):
            if name in actions and name in self.agents:
                a = np.asarray(actions[name], dtype=np.float64).reshape(3)
                if not np.all(np.isfinite(a)):
                    raise ValueError(f"action of {name}: every value must be finite")
                delta[i] = np.clip(a, -1.0, 1.0) * self.scale
        alive = self.sim.step(self.control_steps, command=delta)
        self._steps += 1
        s, ref = self.sim.truth(), self.sim.reference()
        obs = self._observe()
        rewards, terms, truncs, infos = {}, {}, {}, {}
        for i, name in enumerate(self.agents):
            e = s[i, :3] - ref[i, :3]
            err = np.sqrt(np.sum(e * e))
            err = err if np.isfinite(err) else 1e6
            rewards[name] = float(-(err + self.effort_weight * np.sqrt(np.sum(delta[i] * delta[i]))))
            terms[name] = not alive
            truncs[name] = alive and self._steps >= self.max_steps
            infos[name] = {"t": self.sim.t}
        if not alive or self._steps >= self.max_steps:
            self.agents = []
        return obs, rewards, terms, truncs, infos
