"""Throughput of skyform.Batch from Python: W worlds of the §4.1 quadrotor stepped by a
Python loop, one Rust call per step, call overhead included (docs/performance.md).

    python3 benches/python/batch_throughput.py [--worlds 1024] [--seconds 3]

Rows: step(n=1) with the scenario's own controller; step(n=1) with a delta_u command array
passed every call (what a vector env does); step(n=10); and a single Sim stepped one step
per call as the peer in the same run. Agent-steps/s = worlds × steps / wall time (median
and fastest of --repeats windows), and per CPU-second of the process.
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


def window(make, step, per_call):
    obj = make()
    step(obj)  # first call outside the window
    calls, t0, c0 = 0, time.perf_counter(), time.process_time()
    while (el := time.perf_counter() - t0) < args.seconds:
        for _ in range(10):
            step(obj)
        calls += 10
    cpu = time.process_time() - c0
    return calls * per_call / el, calls * per_call / cpu


W = args.worlds
zeros = np.zeros((W, 1, 3))
rows = [
    (f"Batch({W}).step()", lambda: skyform.Batch(s, worlds=W), lambda b: b.step(), W),
    (f"Batch({W}, delta_u).step(command=…)", lambda: skyform.Batch(s, worlds=W, control="delta_u"),
     lambda b: b.step(command=zeros), W),
    (f"Batch({W}).step(10)", lambda: skyform.Batch(s, worlds=W), lambda b: b.step(10), 10 * W),
    ("Sim.step() (one world, one step per call)", lambda: skyform.Sim(s), lambda x: x.step(), 1),
]
# round-robin over the rows, so that the load of a shared machine drifts into all alike
rates = [[] for _ in rows]
for _ in range(args.repeats):
    for k, (_, make, step, per_call) in enumerate(rows):
        rates[k].append(window(make, step, per_call))
medians = []
print("wall: agent-steps per second; cpu: per CPU-second of this process (all its threads),")
print("which a shared machine's load does not dilute")
for (label, *_), r in zip(rows, rates):
    wall = sorted(x[0] for x in r)
    cpu = sorted(x[1] for x in r)
    medians.append(wall[len(wall) // 2])
    print(f"{label:<44} wall median {medians[-1] / 1e6:5.2f} M, fastest {wall[-1] / 1e6:5.2f} M;"
          f" cpu median {cpu[len(cpu) // 2] / 1e6:5.2f} M")
print(f"Batch step() / single Sim step() (wall medians): {medians[0] / medians[3]:.1f}×")
