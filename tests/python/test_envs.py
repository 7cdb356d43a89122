"""skyform.envs: Gymnasium `skyform/Tracking-v0` (single and vector) and PettingZoo
`formation_v0`, judged by the ecosystems' own checkers."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test

import skyform
import skyform.envs
from skyform.envs import formation_v0

ROOT = Path(__file__).resolve().parents[2]


def test_tracking_passes_check_env() -> None:
    env = gymnasium.make("skyform/Tracking-v0")
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert obs.shape == (12,) and obs.dtype == np.float32
    # the start is drawn within init_error = 0.5 m of ξ_r(0); at rest, so the velocity
    # error is −ξ̇_r(0) = −(0, 0.5, 0.5) m/s on the helix
    assert 0 < np.linalg.norm(obs[:3]) <= 0.5
    assert np.allclose(obs[3:6], [0.0, -0.5, -0.5])


def test_tracking_rewards_follow_the_error_and_truncate() -> None:
    env = gymnasium.make("skyform/Tracking-v0", episode_seconds=2.0)
    obs, _ = env.reset(seed=0)
    rewards, n = [], 0
    while True:
        obs, r, term, trunc, info = env.step(np.zeros(3, np.float32))
        rewards.append(r)
        n += 1
        if term or trunc:
            break
    assert trunc and not term and n == 200, (n, term, trunc)  # 2 s of 10 ms steps
    # zero action = skyform's PTSMC alone: the error falls, so the reward rises
    assert rewards[-1] > rewards[0] and rewards[-1] > -0.1
    # a saturated push away diverges from the reference: terminated by max_error
    env = gymnasium.make("skyform/Tracking-v0", max_error=1.0, max_correction=50.0)
    env.reset(seed=0)
    for _ in range(500):
        _, r, term, trunc, _ = env.step(np.ones(3, np.float32))
        if term or trunc:
            break
    assert term, "the runaway is terminated"


def test_vector_env_equals_single_envs() -> None:
    n = 4
    venv = gymnasium.make_vec("skyform/Tracking-v0", num_envs=n, vectorization_mode="vector_entry_point",
                              episode_seconds=0.5)
    assert isinstance(venv.unwrapped, skyform.envs.TrackingVectorEnv)
    singles = [gymnasium.make("skyform/Tracking-v0", episode_seconds=0.5) for _ in range(n)]
    obs, _ = venv.reset(seed=11)
    ref = np.stack([e.reset(seed=11 + k)[0] for k, e in enumerate(singles)])
    assert np.array_equal(obs, ref)
    rng = np.random.default_rng(5)
    pending = np.zeros(n, bool)
    resets = 0
    for t in range(130):  # 2.6 episodes of 50 steps: autoreset is crossed twice
        a = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
        obs, rew, term, trunc, _ = venv.step(a)
        rows = []
        for k, e in enumerate(singles):
            if pending[k]:
                o, _ = e.reset()
                rows.append((o, 0.0, False, False))
                resets += 1
            else:
                o, r, te, tr, _ = e.step(a[k])
                rows.append((o, r, te, tr))
        assert np.array_equal(obs, np.stack([r[0] for r in rows])), t
        assert np.array_equal(rew, np.array([r[1] for r in rows])), t
        assert np.array_equal(term, [r[2] for r in rows]) and np.array_equal(trunc, [r[3] for r in rows])
        pending = term | trunc
    assert resets == 2 * n


def test_bad_env_input_raises() -> None:
    with pytest.raises(TypeError, match="unknown options"):
        gymnasium.make("skyform/Tracking-v0", speed=3)
    with pytest.raises(ValueError, match="max_correction"):
        gymnasium.make("skyform/Tracking-v0", max_correction=float("nan"))
    env = gymnasium.make("skyform/Tracking-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0, 0], np.float32))
    with pytest.raises(ValueError):
        env.step(np.zeros(4, np.float32))
    with pytest.raises(ValueError, match="agents"):
        skyform.envs.TrackingEnv(scenario=skyform.Scenario.load(ROOT / "scenarios" / "paper-4.3.toml"))


def test_formation_passes_parallel_api_test() -> None:
    env = formation_v0.parallel_env()
    parallel_api_test(env, num_cycles=250)
    obs, _ = env.reset(seed=1)
    assert set(obs) == {"quad_0", "quad_1", "quad_2"}
    assert obs["quad_0"].shape == (12 + 3 * 2 + 4 * 3,)


def test_formation_default_is_the_shipped_4_3() -> None:
    shipped = skyform.Scenario.load(ROOT / "scenarios" / "paper-4.3.toml").parameters()
    assert skyform.Scenario.from_toml(formation_v0.PAPER_4_3).parameters() == shipped


def test_formation_sees_obstacles_when_near() -> None:
    # §4.3: the leader flies [0, t, t] towards the sphere at (0, 80, 80) of radius 50; its
    # surface comes within R_ς = 5 m near t ≈ 40 s (‖(0, t, t) − (0, 80, 80)‖ = 55 m)
    env = formation_v0.parallel_env(episode_seconds=60.0, action="delta_u")
    obs, _ = env.reset(seed=0)
    zero = {a: np.zeros(3, np.float32) for a in env.agents}
    first = 12 + 3 * 2  # the first obstacle's slot
    assert not obs["quad_0"][first:first + 4].any()
    seen = None
    for k in range(600):
        obs, *_ = env.step(zero)
        if obs["quad_0"][first + 3] == 50.0:
            seen = env.sim.t
            break
    assert seen is not None and 35.0 < seen < 45.0, seen


def test_formation_gamma_action_moves_the_plan() -> None:
    # action="gamma" (the default): the agent's action replaces the planner's Γ. Γ = +1 ×
    # max_gamma = 5 m/s² on quad_0's z for 1 s from rest moves its plan 2.5 m up
    # (Γt²/2, exact under RK4); quad_1, given Γ = 0, keeps its plan where it started
    env = formation_v0.parallel_env(control_steps=100)
    obs, _ = env.reset(seed=0)
    start = env.sim.desired().copy()
    act = {a: np.zeros(3, np.float32) for a in env.agents}
    act["quad_0"] = np.array([0.0, 0.0, 1.0], np.float32)
    for _ in range(10):
        obs, rew, *_ = env.step(act)
    d = env.sim.desired()
    assert d[0, 2] - start[0, 2] == pytest.approx(2.5, abs=1e-9)
    assert np.array_equal(d[1, :3], start[1, :3])
    # the reward is the distance from the place in the formation: quad_1's reference has
    # moved on at (0, 1, 1) m/s for 1 s while its plan stood still, so about √2 m
    assert rew["quad_1"] == pytest.approx(-np.sqrt(2.0), rel=0.05)
    with pytest.raises(ValueError, match="planner"):
        skyform.Sim(skyform.Scenario.from_toml(""), control="gamma")
