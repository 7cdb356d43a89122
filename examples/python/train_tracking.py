"""A short policy-training loop on skyform/Tracking-v0 (no GPU): the cross-entropy method
(CEM) over a linear policy with a bias, a = clip(W·obs + b, −1, 1), trained on a vector env
that steps all its copies in one Rust call.

    python3 examples/python/train_tracking.py [--iterations 8] [--candidates 8] [--plain]

The task (skyform's, not the paper's): the §4.1 helix flown by skyform's PTSMC *without* the
RBF estimator in an unmodelled constant wind, F = (−1.5, 0, +3) m/s² (`[[disturbance]]`);
the sliding-mode controller alone leaves a steady tracking error of a few centimetres. The
action corrects its command U (δ = 2 m/s² × a), the reward is −(‖P − ξ_d‖ + 0.002‖δ‖) per
10 ms env step, episodes of 1.5 s from within 0.1 m of the reference. ``--plain`` trains on
the default Tracking-v0 instead (the helix without wind, effort weight 0.01, starts within
0.5 m).

Printed: per iteration the return of the current mean policy on that iteration's starts;
at the end the zero policy (the PTSMC alone) against the learned one on 16 starts that
training never saw: mean return and mean tracking error over the last 0.5 s of the episode.
Everything is seeded (same numbers on every run and machine).

Measured (2026-12-13, defaults: 8 iterations × 8 candidates × 2 starts = 19 200 env steps,
192 000 simulation steps, about 1 s of CPU), on 16 held-out starts: in wind the return goes
from −6.393 (PTSMC alone) to −4.950 (+22.6 %) and the steady tracking error from 0.0426 m
to 0.0249 m (the bias learns δ_z ≈ −1.2 m/s² against the +3 m/s² wind). With ``--plain``
it does not learn: −13.165 → −13.347 (−1.4 %), the PTSMC alone being as good as this policy
class gets on the windless helix. tests/python/test_examples.py runs both.
"""

from __future__ import annotations

import argparse

import gymnasium
import numpy as np

import skyform
import skyform.envs  # noqa: F401  (registers skyform/Tracking-v0)

WIND = (
    "[simulation]\nduration = 1000.0\n"
    '[[disturbance]]\nkind = "constant"\naxis = "x"\nvalue = -1.5\n'
    '[[disturbance]]\nkind = "constant"\naxis = "z"\nvalue = 3.0\n'
)
OBS, ACT = 12, 3


def make_env(num_envs: int, plain: bool):
    if plain:
        options = dict(episode_seconds=1.5)
    else:
        options = dict(scenario=skyform.Scenario.from_toml(WIND, name="helix-in-wind"),
                       episode_seconds=1.5, init_error=0.1, effort_weight=0.002)
    return gymnasium.make_vec("skyform/Tracking-v0", num_envs=num_envs,
                              vectorization_mode="vector_entry_point", **options)


def returns(venv, theta: np.ndarray, seeds: list[int]) -> tuple[np.ndarray, np.ndarray, int]:
    """Policies theta (P, 3, 13) each flown from every start in seeds (P × K envs at once).
    Returns per policy the mean return, the mean tracking error over the last third of the
    episode (m), and the env steps taken."""
    p, k = len(theta), len(seeds)
    th = np.repeat(theta, k, axis=0)
    obs, _ = venv.reset(seed=list(seeds) * p)
    total, done = np.zeros(p * k), np.zeros(p * k, bool)
    errors, steps = [], 0
    while not done.all():
        act = np.clip(np.einsum("nij,nj->ni", th[:, :, :OBS], obs) + th[:, :, OBS], -1, 1)
        obs, r, term, trunc, _ = venv.step(act.astype(np.float32))
        total += np.where(done, 0.0, r)
        errors.append(np.where(done, np.nan, np.linalg.norm(obs[:, :3], axis=1)))
        done |= term | trunc
        steps += p * k
    tail = np.array(errors[-len(errors) // 3:])
    err = np.nanmean(tail, axis=0) if np.isfinite(tail).any() else np.full(p * k, np.nan)
    return total.reshape(p, k).mean(1), err.reshape(p, k).mean(1), steps


def train(iterations: int = 8, candidates: int = 8, starts: int = 2, plain: bool = False,
          held_out: int = 16, verbose: bool = True) -> dict:
    """CEM: sample candidates around the mean, keep the best quarter, refit mean and spread.
    Candidate 0 is the current mean itself (its return is what is printed)."""
    venv = make_env(candidates * starts, plain)
    rng = np.random.default_rng(0)
    mean = np.zeros((ACT, OBS + 1))  # the zero policy: the PTSMC alone
    spread = np.full((ACT, OBS + 1), 0.05)
    spread[:, OBS] = 0.3  # the bias may move further than the gains
    elite = max(1, candidates // 4)
    env_steps = 0
    for it in range(iterations):
        theta = mean + spread * rng.normal(size=(candidates, ACT, OBS + 1))
        theta[0] = mean
        seeds = list(range(100 + starts * it, 100 + starts * (it + 1)))
        r, _, n = returns(venv, theta, seeds)
        env_steps += n
        best = theta[np.argsort(r)[-elite:]]
        mean, spread = best.mean(0), np.maximum(best.std(0), 0.005)
        if verbose:
            print(f"iteration {it}: return of the mean policy {r[0]:8.3f}, of the elite "
                  f"{np.sort(r)[-elite:].mean():8.3f}; bias b = {np.round(mean[:, OBS], 3)}")
    test = make_env(held_out, plain)
    seeds = list(range(10_000, 10_000 + held_out))
    r0, e0, _ = returns(test, np.zeros((1, ACT, OBS + 1)), seeds)
    r1, e1, _ = returns(test, mean[None], seeds)
    out = dict(zero_return=float(r0[0]), learned_return=float(r1[0]), zero_error=float(e0[0]),
               learned_error=float(e1[0]), env_steps=env_steps, policy=mean)
    if verbose:
        print(f"\ntraining: {env_steps} env steps ({10 * env_steps} simulation steps)")
        print(f"{held_out} held-out starts        mean return   tracking error, last third (m)")
        print(f"zero policy (PTSMC alone)  {r0[0]:10.3f}    {e0[0]:.4f}")
        print(f"learned linear policy      {r1[0]:10.3f}    {e1[0]:.4f}")
        gain = (r1[0] - r0[0]) / abs(r0[0])
        print(f"return {'improved' if gain > 0 else 'did not improve'}: {100 * gain:+.1f} %")
    return out


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--iterations", type=int, default=8)
    ap.add_argument("--candidates", type=int, default=8)
    ap.add_argument("--starts", type=int, default=2, help="starts per candidate and iteration")
    ap.add_argument("--plain", action="store_true", help="the default Tracking-v0 (no wind)")
    a = ap.parse_args()
    train(a.iterations, a.candidates, a.starts, a.plain)
