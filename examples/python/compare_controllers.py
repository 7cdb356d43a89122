"""Compare controllers by Monte Carlo: how often each settles within its bound.

    python3 examples/python/compare_controllers.py [--samples 100] [--backend local|ray]

scenarios/montecarlo-4.1.toml flies every variant (PTSMC robust, PTSMC faithful, FTSMC) on
the same random starts (e0 log-uniform in [0.01, 20] m); the rows are those of
`skyform montecarlo`'s samples.csv.
"""

import argparse
from pathlib import Path

import skyform

ROOT = Path(__file__).resolve().parents[2]
ap = argparse.ArgumentParser()
ap.add_argument("--samples", type=int, default=100)
ap.add_argument("--seed", type=int, default=1)
ap.add_argument("--backend", default="local", choices=["local", "ray"])
ap.add_argument("--address", default=None, help="a Ray cluster, e.g. auto or ray://head:10001")
args = ap.parse_args()

s = skyform.Scenario.load(ROOT / "scenarios" / "montecarlo-4.1.toml")
rows = skyform.montecarlo(s, args.samples, args.seed, backend=args.backend, address=args.address)
print(f"{'variant':<16} {'within bound':>12} {'diverged':>9} {'median settling (s)':>20}")
for name, r in rows.items():
    within = sum(x["within_bound"] for x in r)
    diverged = sum(x["status"] == "diverged" for x in r)
    settled = sorted(x["settling_time"] for x in r if x["settling_time"] is not None)
    median = settled[len(settled) // 2] if settled else float("nan")
    print(f"{name:<16} {within:>5}/{len(r):<6} {diverged:>9} {median:>20.3f}")
a, b = list(rows)[:2]
wins = sum(x["within_bound"] and not y["within_bound"] for x, y in zip(rows[a], rows[b]))
loss = sum(y["within_bound"] and not x["within_bound"] for x, y in zip(rows[a], rows[b]))
print(f"paired on the same starts: {a} alone within bound on {wins}, {b} alone on {loss}")
