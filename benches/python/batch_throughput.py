"""Throughput of skyform.Batch from Python: W worlds of the §4.1 quadrotor stepped by a
Python loop, one Rust call per step, call overhead included (docs/performance.md).

    python3 benches/python/batch_throughput.py [--worlds 1024] [--seconds 3]

Rows: step(n=1) with the scenario's own controller; step(n=1) with a delta_u command array
passed every call (what a vector env does); step(n=10); and a single Sim stepped one step
per call as the peer in the same run. Agent-steps/s = worlds × steps / wall time; the
median of --repeats timed windows is printed with the fastest.
"""

import argparse
import time

import numpy as np

import skyform

ap = argparse.ArgumentParser()
ap.add_argument("--worlds", type=int, default=1024)
ap.add_argument("--seconds", type=float, default=3.0, help="per timed window")
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()

s = skyform.Scenario.from_toml("[simulation]\nduration = 1000.0\n")  # the §4.1 setup


def measure(label, make, step, per_call):
    rates = []
    for _ in range(args.repeats):
        obj = make()
        calls, t0 = 0, time.perf_counter()
        while (el := time.perf_counter() - t0) < args.seconds:
            for _ in range(10):
                step(obj)
            calls += 10
        rates.append(calls * per_call / el)
    rates.sort()
    print(f"{label:<46} median {rates[len(rates) // 2] / 1e6:6.3f} M agent-steps/s   fastest {rates[-1] / 1e6:6.3f} M")
    return rates[len(rates) // 2]


W = args.worlds
zeros = np.zeros((W, 1, 3))
b1 = measure(f"Batch({W}).step()", lambda: skyform.Batch(s, worlds=W), lambda b: b.step(), W)
b2 = measure(f"Batch({W}, delta_u).step(command=…)", lambda: skyform.Batch(s, worlds=W, control="delta_u"),
             lambda b: b.step(command=zeros), W)
b3 = measure(f"Batch({W}).step(10)", lambda: skyform.Batch(s, worlds=W), lambda b: b.step(10), 10 * W)
s1 = measure("Sim.step() (one world, one step per call)", lambda: skyform.Sim(s), lambda x: x.step(), 1)
print(f"Batch step() / single Sim step(): {b1 / s1:.0f}×")
