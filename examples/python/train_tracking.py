"""A short policy-training loop on skyform/Tracking-v0 (no GPU): augmented random search
(Mania et al. 2018) of a linear policy a = clip(W·obs) over a vector env that steps all
its copies in one Rust call.

    python3 examples/python/train_tracking.py [--iterations 10] [--envs 16]

The policy corrects the PTSMC's position command U; the reward is −(tracking error +
effort). Printed: the mean return of the current policy per iteration on fixed starts
(zero policy = skyform's PTSMC alone, the starting point).

Measured (2026-12-13, 10 iterations, 64 000 env steps, under 2 s): the return went from
-13.81 to -13.88, i.e. the PTSMC alone stayed best; proportional corrections a = -k·e are
worse too (k = 0.1: -13.50 vs -13.38 on 8 starts). The loop shows the API, not a policy
that beats the controller.
"""

import argparse

import gymnasium
import numpy as np

import skyform.envs  # noqa: F401  (registers skyform/Tracking-v0)

ap = argparse.ArgumentParser()
ap.add_argument("--iterations", type=int, default=10)
ap.add_argument("--envs", type=int, default=16, help="perturbation directions ×2")
ap.add_argument("--seconds", type=float, default=1.0, help="episode length (s)")
args = ap.parse_args()

n = 2 * args.envs
venv = gymnasium.make_vec("skyform/Tracking-v0", num_envs=n, vectorization_mode="vector_entry_point",
                          episode_seconds=args.seconds)
obs_dim, act_dim = 12, 3
rng = np.random.default_rng(0)
W = np.zeros((act_dim, obs_dim))
step_size, noise = 0.02, 0.05


def returns(weights: np.ndarray, seed: int) -> np.ndarray:
    """One episode per env; weights (n, act, obs). Env k and k + envs start alike (the
    mirrored perturbations are compared on the same start). Returns the n returns."""
    starts = [seed + k for k in range(args.envs)]
    obs, _ = venv.reset(seed=starts + starts)
    total = np.zeros(n)
    done = np.zeros(n, bool)
    steps = 0
    while not done.all():
        act = np.clip(np.einsum("nij,nj->ni", weights, obs), -1, 1).astype(np.float32)
        obs, r, term, trunc, _ = venv.step(act)
        total += np.where(done, 0.0, r)
        done |= term | trunc
        steps += 1
    return total, steps


agent_steps = 0
for it in range(args.iterations):
    base, steps = returns(np.repeat(W[None], n, axis=0), seed=1000)
    agent_steps += n * steps
    deltas = rng.normal(size=(args.envs, act_dim, obs_dim))
    plus_minus = np.concatenate([W + noise * deltas, W - noise * deltas])
    r, steps = returns(plus_minus, seed=1000)  # the same starts: common random numbers
    agent_steps += n * steps
    rp, rm = r[: args.envs], r[args.envs:]
    sigma = np.std(r) + 1e-9
    W += step_size / (args.envs * sigma) * np.einsum("k,kij->ij", rp - rm, deltas)
    print(f"iteration {it:2d}: mean return of the policy {base.mean():8.3f}  (env steps so far {agent_steps})")
final, _ = returns(np.repeat(W[None], n, axis=0), seed=1000)
print(f"final: {final.mean():.3f}")
