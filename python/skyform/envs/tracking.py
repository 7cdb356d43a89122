"""``skyform/Tracking-v0``: one quadrotor tracking a reference (default the §4.1 helix),
with an action that corrects the position-loop command U of skyform's controller.

Skyform's, not the paper's: the paper has no learning. Each env step holds the action for
``control_steps`` simulation steps of dt (default 10 × 1 ms). The inner loops (thrust and
attitude extraction, command filter, attitude PTSMC) are skyform's, unchanged.

- action: Box([-1, 1]³), scaled by ``max_correction`` (m/s²) into δ, so U = U_PTSMC + δ.
- observation (float32, 12): tracking error P − ξ_d (m), velocity error Ṗ − ξ̇_d (m/s),
  attitude roll/pitch/yaw (rad), attitude rates (rad/s). With ``observe="sensors"`` (the
  scenario needs a ``[sensors]`` section) P, Ṗ and the attitude are the vehicle's estimate
  (``[estimation]``, what its controllers read; :meth:`skyform.Sim.state`), not the truth.
- reward: −(‖P − ξ_d‖ + ``effort_weight``·‖δ‖) per env step, from the true P.
- terminated: the simulation diverged (skyform's limits) or the true ‖P − ξ_d‖ >
  ``max_error``; truncated after ``episode_seconds``.
- reset: the start is ξ_r(0) plus an offset drawn uniformly in a ball of radius
  ``init_error`` (m), at rest and level, from the env's seeded generator.

:class:`TrackingVectorEnv` steps N copies in one :class:`skyform.Batch` call; for the same
seeds and actions its trajectories equal N single envs' exactly (the same arithmetic, in
the same order, on each row).
"""

from __future__ import annotations

from typing import Any, Optional

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

import skyform

# the §4.1 setup: an empty scenario is the paper's helix with PTSMC (docs/scenarios.md);
# the duration only bounds a run, the env truncates by itself
HELIX = "[simulation]\nduration = 1000.0\n"


def _scenario(scenario: Any) -> skyform.Scenario:
    if scenario is None:
        return skyform.Scenario.from_toml(HELIX, name="tracking")
    if isinstance(scenario, skyform.Scenario):
        return scenario
    return skyform.Scenario.load(scenario)


class _Core:
    """The arithmetic shared by the single and the vector env, on arrays of N rows."""

    def __init__(self, scenario, max_correction, effort_weight, max_error, init_error,
                 control_steps, episode_seconds, observe):
        self.scenario = _scenario(scenario)
        if self.scenario.agents() != 1:
            raise ValueError("Tracking-v0 flies one quadrotor: the scenario has "
                             f"{self.scenario.agents()} agents")
        for name, v in [("max_correction", max_correction), ("max_error", max_error),
                        ("episode_seconds", episode_seconds)]:
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name}={v}: allowed a finite number > 0")
        if not (np.isfinite(effort_weight) and effort_weight >= 0):
            raise ValueError(f"effort_weight={effort_weight}: allowed a finite number >= 0")
        if not (np.isfinite(init_error) and init_error >= 0):
            raise ValueError(f"init_error={init_error}: allowed a finite number >= 0")
        if int(control_steps) != control_steps or control_steps < 1:
            raise ValueError(f"control_steps={control_steps}: allowed an integer >= 1")
        self.max_correction = float(max_correction)
        self.effort_weight = float(effort_weight)
        self.max_error = float(max_error)
        self.init_error = float(init_error)
        self.control_steps = int(control_steps)
        dt = float(self.scenario.parameters()["simulation"]["dt"])
        self.max_steps = max(1, int(round(episode_seconds / (dt * self.control_steps))))
        self.action_space = spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, (12,), np.float32)
        # the initial state (agents × 12) at the reference start, filled per reset
        # (the probe also refuses an observe= the scenario cannot give)
        probe = skyform.Sim(self.scenario, observe=observe)
        self.observe_mode = observe
        self.start = probe.desired()[0, :3].copy()

    def initial(self, rng: np.random.Generator) -> tuple[np.ndarray, int]:
        """An initial state (1 × 12) and a gust seed drawn from ``rng``."""
        d = rng.normal(size=3)
        n = np.sqrt(np.sum(d * d))
        r = self.init_error * rng.uniform() ** (1.0 / 3.0)
        init = np.zeros((1, 12))
        init[0, :3] = self.start + (d / n if n > 0 else d) * r
        return init, int(rng.integers(0, 2**63))

    def delta(self, actions: np.ndarray) -> np.ndarray:
        a = np.asarray(actions, dtype=np.float64).reshape(-1, 1, 3)
        if not np.all(np.isfinite(a)):
            raise ValueError("action: every value must be finite")
        return np.clip(a, -1.0, 1.0) * self.max_correction

    def observe(self, state: np.ndarray, desired: np.ndarray) -> np.ndarray:
        """(N, 1, 12) states and (N, 1, 6) targets → (N, 12) float32 observations."""
        s, d = state[:, 0, :], desired[:, 0, :]
        obs = np.concatenate([s[:, 0:3] - d[:, 0:3], s[:, 3:6] - d[:, 3:6], s[:, 6:12]], axis=1)
        return np.nan_to_num(obs, nan=0.0, posinf=1e30, neginf=-1e30).astype(np.float32)

    def judge(self, state, desired, delta, alive):
        """Rewards and terminations of N rows."""
        e = state[:, 0, 0:3] - desired[:, 0, 0:3]
        err = np.sqrt(np.sum(e * e, axis=1))
        effort = np.sqrt(np.sum(delta[:, 0, :] * delta[:, 0, :], axis=1))
        err = np.where(np.isfinite(err), err, self.max_error)
        reward = -(err + self.effort_weight * effort)
        terminated = (~alive) | (err > self.max_error)
        return reward.astype(np.float64), terminated


_DEFAULTS = dict(max_correction=2.0, effort_weight=0.01, max_error=5.0, init_error=0.5,
                 control_steps=10, episode_seconds=5.0, observe="truth")


class TrackingEnv(gymnasium.Env):
    """One quadrotor tracking the §4.1 helix; see the module docs."""

    metadata = {"render_modes": []}

    def __init__(self, scenario=None, render_mode=None, **options):
        unknown = set(options) - set(_DEFAULTS)
        if unknown:
            raise TypeError(f"unknown options {sorted(unknown)}; allowed {sorted(_DEFAULTS)}")
        if render_mode is not None:
            raise ValueError("Tracking-v0 has no render modes")
        self.core = _Core(scenario, **{**_DEFAULTS, **options})
        self.action_space = self.core.action_space
        self.observation_space = self.core.observation_space
        self.sim = skyform.Sim(self.core.scenario, control="delta_u",
                               observe=self.core.observe_mode)
        self._steps = 0

    def _obs(self):
        return self.core.observe(self.sim.state()[None], self.sim.desired()[None])[0]

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        init, gust = self.core.initial(self.np_random)
        self.sim.reset(seed=gust, initial=init)
        self._steps = 0
        return self._obs(), {"t": self.sim.t}

    def step(self, action):
        delta = self.core.delta(action)
        alive = self.sim.step(self.core.control_steps, command=delta[0])
        self._steps += 1
        truth, desired = self.sim.truth()[None], self.sim.desired()[None]
        reward, terminated = self.core.judge(truth, desired, delta, np.array([alive]))
        truncated = self._steps >= self.core.max_steps and not terminated[0]
        info = {"t": self.sim.t}
        if not alive:
            info["divergence"] = self.sim.divergence
        return (self.core.observe(self.sim.state()[None], desired)[0], float(reward[0]),
                bool(terminated[0]), bool(truncated), info)


class TrackingVectorEnv(VectorEnv):
    """N Tracking-v0 envs stepped in one :class:`skyform.Batch` call (next-step autoreset)."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, scenario=None, render_mode=None, **options):
        unknown = set(options) - set(_DEFAULTS)
        if unknown:
            raise TypeError(f"unknown options {sorted(unknown)}; allowed {sorted(_DEFAULTS)}")
        if render_mode is not None:
            raise ValueError("Tracking-v0 has no render modes")
        self.core = _Core(scenario, **{**_DEFAULTS, **options})
        self.num_envs = int(num_envs)
        self.batch = skyform.Batch(self.core.scenario, worlds=self.num_envs, control="delta_u",
                                   observe=self.core.observe_mode)
        self.single_action_space = self.core.action_space
        self.single_observation_space = self.core.observation_space
        self.action_space = gymnasium.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.observation_space = gymnasium.vector.utils.batch_space(
            self.single_observation_space, self.num_envs)
        self._rngs = [np.random.default_rng() for _ in range(self.num_envs)]
        self._steps = np.zeros(self.num_envs, dtype=np.int64)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)

    def _reset_worlds(self, worlds):
        inits, gusts = [], []
        for k in worlds:
            init, gust = self.core.initial(self._rngs[k])
            inits.append(init)
            gusts.append(gust)
        self.batch.reset(seed=gusts, worlds=list(worlds), initial=np.stack(inits))
        self._steps[list(worlds)] = 0

    def reset(self, *, seed=None, options=None):
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, int):
            seeds = [seed + k for k in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed has {len(seeds)} entries for {self.num_envs} envs")
        for k, s in enumerate(seeds):
            self._rngs[k], _ = gymnasium.utils.seeding.np_random(s)
        self._reset_worlds(range(self.num_envs))
        self._autoreset[:] = False
        obs = self.core.observe(self.batch.state(), self.batch.desired())
        return obs, {"t": self.batch.t}

    def step(self, actions):
        delta = self.core.delta(actions)
        if delta.shape[0] != self.num_envs:
            raise ValueError(f"actions: {delta.shape[0]} rows for {self.num_envs} envs")
        delta[self._autoreset] = 0.0
        alive = self.batch.step(self.core.control_steps, command=delta)
        self._steps += 1
        desired = self.batch.desired()
        reward, terminated = self.core.judge(self.batch.truth(), desired, delta, alive)
        truncated = (self._steps >= self.core.max_steps) & ~terminated
        state = self.batch.state()
        # next-step autoreset: envs done at the last step start again now
        done_before = np.flatnonzero(self._autoreset)
        if done_before.size:
            self._reset_worlds(done_before)
            state, desired = self.batch.state(), self.batch.desired()
            reward[done_before] = 0.0
            terminated[done_before] = False
            truncated[done_before] = False
        obs = self.core.observe(state, desired)
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, {"t": self.batch.t}
