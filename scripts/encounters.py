#!/usr/bin/env python3
"""Writes the encounter benchmark scenarios scenarios/encounter-*.toml
(docs/encounters.md). Run from the repository root: python3 scripts/encounters.py
Every agent flies a straight reference at constant speed; nothing is tuned per rule."""
import math

HEAD = """[simulation]
duration = {duration}
output_every = 500

[reference]
kind = "line"
start = {s0}
velocity = {v0}

[initial]
from_reference = true

[controller.estimator]
kind = "rbf"

# Bodies pass through each other here, as in the paper (collisions are ours: docs/scenarios.md).
[collisions]
enabled = false

[planner]
"""


def f(x):
    return f"{x:.6f}".rstrip("0").rstrip(".") if "." in f"{x:.6f}" else f"{x}"


def vec(v):
    return "[" + ", ".join(f"{float(f(c)) + 0.0!r}" for c in v) + "]"


def variant(name, agents, duration, extra=""):
    """agents: list of (start, velocity); the first is the leader."""
    (s0, v0), rest = agents[0], agents[1:]
    lines = [f'[[variants]]\nname = "{name}"',
             f"[variants.reference]\nkind = \"line\"\nstart = {vec(s0)}\nvelocity = {vec(v0)}",
             "[variants.formation]",
             "offsets = [" + ", ".join("[0.0, 0.0, 0.0]" for _ in rest) + "]",
             "references = [\n" + ",\n".join(
                 f'  {{ kind = "line", start = {vec(s)}, velocity = {vec(v)} }}' for s, v in rest) + ",\n]"]
    return "\n".join(lines) + "\n" + extra


def write(name, description, comment, variants, tail=""):
    first = variants[0][1][0]
    duration = max(v[2] for v in variants)  # one duration per file: `--set` can shorten it
    text = (f"# Encounter benchmark (skyform's, beyond the paper; docs/encounters.md, written by\n"
            f"# scripts/encounters.py). {comment}\n"
            f"# The default planner; `--set planner.virtual_force.rule=…` picks a rule.\n"
            f'name = "{name}"\ndescription = "{description}"\n\n'
            + HEAD.format(duration=float(duration), s0=vec(first[0]), v0=vec(first[1]))
            + tail + "\n" + "\n".join(variant(*v) for v in variants))
    open(f"scenarios/{name}.toml", "w").write(text)


def swap(points, speed=1.0):
    return [(p, [-speed * c / math.hypot(*p_c) for c in p_c])
            for p, p_c in ((p, [p[0], p[1], p[2] - Z]) for p in points)]


Z = 10.0
circle = []
for n in (2, 3, 4, 8, 16, 32):
    r = 20.0 if n <= 16 else 32.0
    pts = [[r * math.cos(2 * math.pi * k / n), r * math.sin(2 * math.pi * k / n), Z] for k in range(n)]
    circle.append((f"n{n}", swap(pts), 2 * r + 40))
write("encounter-circle", "antipodal swaps on a circle, N = 2 … 32",
      "N agents on a horizontal circle (radius 20 m, 32 m for N = 32) fly\n# through its centre to their antipodes at 1 m/s.", circle)

sphere = []
Z = 30.0
for n in (6, 14, 26):
    dirs = []
    for x in (-1, 0, 1):
        for y in (-1, 0, 1):
            for z in (-1, 0, 1):
                k = abs(x) + abs(y) + abs(z)
                if (n == 6 and k == 1) or (n == 14 and k in (1, 3)) or (n == 26 and k > 0):
                    dirs.append((x, y, z))
    pts = [[20.0 * d[0] / math.sqrt(sum(c * c for c in d)), 20.0 * d[1] / math.sqrt(sum(c * c for c in d)),
            Z + 20.0 * d[2] / math.sqrt(sum(c * c for c in d))] for d in dirs]
    sphere.append((f"n{n}", swap(pts), 80.0))
write("encounter-sphere", "antipodal swaps on a sphere (3-D), N = 6, 14, 26",
      "N agents on a sphere of radius 20 m centred 30 m up (the 6 faces,\n# + 8 corners, + 12 edges of a cube, projected) fly through its centre to their antipodes.", sphere)

cross = []
for deg in (30, 60, 90, 120, 150):
    t = math.radians(deg)
    d = [math.cos(t), math.sin(t), 0.0]
    cross.append((f"deg{deg}", [([-20.0, 0.0, 10.0], [1.0, 0.0, 0.0]), ([-20 * d[0], -20 * d[1], 10.0], d)], 60.0))
write("encounter-crossing", "two agents crossing at 30°–150°",
      "Two agents at 1 m/s reach the origin together at t = 20 s, their\n# paths crossing at the variant's angle (90° is encounter-cross-90).", cross)

off = []
for name, o in (("lateral-0.1", [0, 0.1, 0]), ("lateral-0.5", [0, 0.5, 0]), ("lateral-1", [0, 1.0, 0]),
                ("vertical-0.1", [0, 0, 0.1]), ("vertical-0.5", [0, 0, 0.5])):
    off.append((name, [([-20.0, 0.0, 10.0], [1.0, 0.0, 0.0]), ([20.0 + o[0], o[1], 10.0 + o[2]], [-1.0, 0.0, 0.0])], 80.0))
write("encounter-offset", "head-on with small lateral and vertical offsets",
      "A head-on swap (as encounter-swap-2) with the second path shifted\n# sideways or up by the variant's offset.", off)

over = []
for v in (1.0, 1.5, 2.0):
    over.append((f"speed-{v:g}", [([0.0, 0.0, 10.0], [0.5, 0.0, 0.0]), ([-20.0, 0.0, 10.0], [v, 0.0, 0.0])],
                 max(80.0, 20.0 / (v - 0.5) + 40.0)))
write("encounter-overtake", "overtaking on the same line at different speeds",
      "The second agent flies the first one's line from 20 m behind, faster\n# (1, 1.5, 2 m/s against 0.5 m/s).", over)

obst = ""
for c, r in (([0.0, 0.0, 10.0], 3.0), ([8.0, 5.0, 10.0], 2.0), ([-8.0, -5.0, 10.0], 2.0), ([6.0, -7.0, 12.0], 2.0),
             ([-6.0, 7.0, 8.0], 2.0)):
    obst += f"[[obstacles]]\ncenter = {vec(c)}\nradius = {r!r}\n\n"
field = []
for n in (2, 4, 8):
    pts = [[25.0 * math.cos(2 * math.pi * k / n + 0.3), 25.0 * math.sin(2 * math.pi * k / n + 0.3), 10.0]
           for k in range(n)]
    Z = 10.0
    field.append((f"n{n}", swap(pts), 90.0))
write("encounter-obstacles", "antipodal swap through a field of obstacles",
      "N agents on a circle of radius 25 m swap through five spheres\n# (radius 3 m at the centre, four of 2 m around it).", field, tail=obst)
