"""skyform against crazyflow 0.4.0 in the same invocation (docs/performance.md, "Against
crazyflow").

    pip install crazyflow==0.4.0      # JAX on CPU, MuJoCo; Python >= 3.11; not a test dependency
    python3 benches/python/crazyflow_compare.py [--n 100 1000 10000] [--worlds 1024]
        [--seconds 2] [--repeats 3]

Both sides fly N independent quadrotors, each holding its own point (no interaction; skyform
on a lattice), dt = 1 ms, and are stepped from a Python loop:

- crazyflow: ``Sim(n_worlds=N, n_drones=1, control=Control.state, integrator=rk4,
  freq=1000)`` (N independent quadrotors as N worlds of one, its batched fast path: one
  world of N drones builds an N-drone MuJoCo model, 90 s at N = 1 000 here) with the state, attitude and force-torque controllers at 1 kHz too (its
  defaults are 500 Hz dynamics, 100 Hz state control), so that like skyform it runs its
  whole controller (Mellinger state → attitude → force/torque → rotor speeds) every step;
  first-principles dynamics (rotor speeds with motor lag), RK4, float32 (JAX's default),
  jit-compiled, XLA on the CPU.
- skyform: a lattice formation of N agents hovering (``[formation.lattice]``, hover
  reference, no planner), its default chain (position PTSMC, thrust/attitude extraction,
  command filter, attitude PTSMC) every step, the paper's model (eq 7–10), RK4, float64,
  agents in parallel over the cores (rayon). A second core row flies RotorPy's crazyflie
  airframe (``vehicle.preset = "crazyflie"``: rigid body, quaternion, rotor speeds with
  motor lag and limits), the plant closest to crazyflow's first-principles model.

Rows per N: "loop" = one Python call per 10 steps (crazyflow: ``state_control(cmd)`` +
``step(10)``; skyform: ``Sim.step(10)``), "core" = one call per 1 000 steps (100 at
N ≥ 10 000: 10⁵–10⁶ agent-steps per call either way; crazyflow's ``jax.lax.scan``,
skyform's Rust loop), and skyform's swarm with its APF planner on as well
(neighbours within 5 m interact: more work than crazyflow does). Then W worlds of one
quadrotor, one Python call per step: ``skyform.Batch(W).step()`` against crazyflow
``Sim(n_worlds=W)`` with ``state_control`` + ``step(1)``.

Rates are agent-steps per second of wall time, medians and fastest of --repeats windows, and
per CPU-second of the process (all its threads; what a shared machine's load does not dilute),
measured round-robin per row; JIT compilation (crazyflow compiles on its first two calls)
and three warm-up calls are outside the windows.
The load average is printed before and after (the machine may be shared).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import numpy as np

import skyform

ap = argparse.ArgumentParser()
ap.add_argument("--n", type=int, nargs="+", default=[100, 1000, 10000], help="agents per swarm")
ap.add_argument("--worlds", type=int, default=1024, help="worlds of the one-quadrotor batch rows")
ap.add_argument("--seconds", type=float, default=2.0, help="per timed window")
ap.add_argument("--repeats", type=int, default=3)
args = ap.parse_args()

os.environ.setdefault("JAX_PLATFORMS", "cpu")
os.chdir(tempfile.gettempdir())  # MuJoCo writes MUJOCO_LOG.TXT into the working directory
try:
    import jax
    from crazyflow.control import Control
    from crazyflow.sim import Sim as CfSim
    from crazyflow.sim.integration import Integrator
except ImportError as e:  # a benchmark, not a test: say what is missing
    raise SystemExit(f"crazyflow is not installed ({e}); pip install crazyflow==0.4.0") from e

DT_HZ = 1000


def window(step, per_call, sync=lambda: None):
    """Agent-steps per wall second and per CPU-second of this process (all its threads)
    over one window of at least --seconds."""
    calls, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < args.seconds:
        step()
        calls += 1
    sync()
    return calls * per_call / (time.perf_counter() - t0), calls * per_call / (time.process_time() - c0)


def crazyflow(worlds: int, drones: int, steps: int, command_each_call: bool):
    """A ready crazyflow row: (step, sync) closures, compiled and run once."""
    sim = CfSim(n_worlds=worlds, n_drones=drones, control=Control.state, integrator=Integrator.rk4,
                freq=DT_HZ, state_freq=DT_HZ, attitude_freq=DT_HZ, force_torque_freq=DT_HZ)
    cmd = np.zeros((worlds, drones, 16), np.float32)
    cmd[..., :2] = np.asarray(sim.data.states.pos)[..., :2]  # its start point, 0.5 m up
    cmd[..., 2] = 0.5
    cmd[..., 12] = 1.0  # quaternion (x, y, z, w): level
    sim.state_control(cmd)

    def step():
        if command_each_call:
            sim.state_control(cmd)
        sim.step(steps)

    def sync():
        sim.data.states.pos.block_until_ready()

    # crazyflow's jit traces again on the second call (the data's structure changes after the
    # first step): three calls outside the windows, so that no compilation is timed
    for _ in range(3):
        step()
        sync()
    return step, sync


def lattice(n: int, planner: bool, preset: bool = False) -> skyform.Scenario:
    side = int(round(n ** 0.5))
    count = [side, n // side, 1] if side * (n // side) == n else [n, 1, 1]
    text = (
        "[simulation]\nduration = 100000.0\n"
        '[reference]\nkind = "hover"\nposition = [0.0, 0.0, 0.5]\n'
        "[initial]\nfrom_reference = true\n"
        f"[formation.lattice]\ncount = {count}\nspacing = {4.5 if planner else 1.0}\n"
    )
    if planner:
        text += "[planner]\n"
    if preset:
        # the law measured in docs/performance.md (a preset alone defaults to the skyform design)
        text += '[vehicle]\npreset = "crazyflie"\n'
        text += '[controller.position]\nkind = "ptsmc"\n[controller.attitude]\nkind = "ptsmc"\n'

    return skyform.Scenario.from_toml(text, name=f"lattice-{n}")


def skyform_sim(n: int, steps: int, planner: bool = False, preset: bool = False):
    sim = skyform.Sim(lattice(n, planner, preset))
    assert sim.agents == n
    sim.step(steps)
    return lambda: sim.step(steps)


def skyform_batch(w: int):
    b = skyform.Batch(lattice(1, False), worlds=w)
    b.step()
    return b.step


print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())} ({os.cpu_count()} CPUs)")
print(f"skyform {skyform.__version__}; crazyflow 0.4.0 on jax {jax.__version__} "
      f"({jax.devices()[0].platform}, x64={'on' if jax.config.jax_enable_x64 else 'off'})")

# (label, make → (step, sync), agent-steps per call)
rows = []
for n in args.n:
    core = max(100, min(1000, 10**6 // n))  # steps per "core" call: 10⁵–10⁶ agent-steps
    rows += [
        (f"N={n:<6} crazyflow loop (state_control + step(10))",
         lambda n=n: crazyflow(n, 1, 10, True), 10 * n),
        (f"N={n:<6} skyform   loop (Sim.step(10))",
         lambda n=n: (skyform_sim(n, 10), lambda: None), 10 * n),
        (f"N={n:<6} crazyflow core (step({core}), lax.scan)",
         lambda n=n, c=core: crazyflow(n, 1, c, False), core * n),
        (f"N={n:<6} skyform   core (Sim.step({core}))",
         lambda n=n, c=core: (skyform_sim(n, c), lambda: None), core * n),
        (f"N={n:<6} skyform   core, crazyflie preset (rotor-speed model)",
         lambda n=n, c=core: (skyform_sim(n, c, preset=True), lambda: None), core * n),
        (f"N={n:<6} skyform   core, APF planner on (4.5 m lattice)",
         lambda n=n, c=core: (skyform_sim(n, c, planner=True), lambda: None), core * n),
    ]
W = args.worlds
rows += [
    (f"W={W:<6} crazyflow loop (state_control + step(1))",
     lambda: crazyflow(W, 1, 1, True), W),
    (f"W={W:<6} skyform   loop (Batch.step())",
     lambda: (skyform_batch(W), lambda: None), W),
]

made = []
for label, make, per_call in rows:
    t0 = time.perf_counter()
    made.append(make())
    print(f"  ready: {label} ({time.perf_counter() - t0:.1f} s to build, compile and run once)", flush=True)
rates = [[] for _ in rows]
for _ in range(args.repeats):
    for k, ((step, sync), (_, _, per_call)) in enumerate(zip(made, rows)):
        rates[k].append(window(step, per_call, sync))

med = {}
print()
print(f"| row | agent-steps/s, wall, median of {args.repeats} | fastest | per CPU-second, median |")
print("|---|---|---|---|")
for (label, *_), r in zip(rows, rates):
    wall, cpu = sorted(x[0] for x in r), sorted(x[1] for x in r)
    med[label] = wall[len(wall) // 2]
    print(f"| {label} | {med[label] / 1e6:.3f} M | {wall[-1] / 1e6:.3f} M | {cpu[len(cpu) // 2] / 1e6:.3f} M |")
print()
print("ratios skyform / crazyflow (medians):")
keys = list(med)
for n in args.n:
    pick = {k.split()[2] + " " + k.split()[1]: med[k] for k in keys if k.startswith(f"N={n} ")}
    print(f"  N={n}: loop {pick['loop skyform'] / pick['loop crazyflow']:.2f}x, "
          f"core {pick['core skyform'] / pick['core crazyflow']:.2f}x")
lw = [med[k] for k in keys if k.startswith(f"W={W} ")]
print(f"  W={W} one quadrotor per world, one call per step: {lw[1] / lw[0]:.2f}x "
      f"(skyform Batch {lw[1] / 1e6:.2f} M agent-steps/s, target >= 1 M)")
print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
