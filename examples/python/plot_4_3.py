"""Run the paper's §4.3 formation with obstacles and plot it (matplotlib).

    python3 examples/python/plot_4_3.py [--duration 200] [--out formation-4.3.png]

The three quadrotors fly [0, t, t] ± [60, 0, 0] through three spheres of radius 50 m;
the APF planner's virtual force steers them around (scenarios/paper-4.3.toml).
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import skyform  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]

ap = argparse.ArgumentParser()
ap.add_argument("--duration", type=float, default=200.0)
ap.add_argument("--out", default="formation-4.3.png")
args = ap.parse_args()

s = skyform.Scenario.load(ROOT / "scenarios" / "paper-4.3.toml").set("simulation.duration", args.duration)
run = skyform.run(s)
ts = run.timeseries
print(f"{run.status}: {len(ts['t'])} rows, t_end = {run.summary['t_end']:.1f} s")

fig = plt.figure(figsize=(11, 5))
ax = fig.add_subplot(1, 2, 1, projection="3d")
for a in np.unique(ts["agent"]):
    m = ts["agent"] == a
    ax.plot(ts["x"][m], ts["y"][m], ts["z"][m], label=f"quadrotor {a}")
u, v = np.mgrid[0:2 * np.pi:30j, 0:np.pi:15j]
for o in run.summary["parameters"]["obstacles"]:
    (cx, cy, cz), r = o["center"], o["radius"]
    ax.plot_wireframe(cx + r * np.cos(u) * np.sin(v), cy + r * np.sin(u) * np.sin(v), cz + r * np.cos(v),
                      color="grey", alpha=0.2, linewidth=0.5)
ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
ax.legend()
bx = fig.add_subplot(1, 2, 2)
for a in np.unique(ts["agent"]):
    m = ts["agent"] == a
    bx.plot(ts["t"][m], np.sqrt(ts["ex"][m] ** 2 + ts["ey"][m] ** 2 + ts["ez"][m] ** 2), label=f"quadrotor {a}")
bx.set_yscale("log"), bx.set_xlabel("t (s)"), bx.set_ylabel("‖P − ξ_d‖ (m)")
bx.legend()
fig.tight_layout()
fig.savefig(args.out, dpi=110)
print(f"wrote {args.out}")
