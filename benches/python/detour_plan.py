"""A pure-Python transliteration of skyform's APF planner (eq 15-16; a port of the Rust, so it
shares its readings: the independent cross-check is tests/python/independent) with skyform's
`detour` virtual force and a 5 m attraction limit, for the leader of §4.3
(`scenarios/paper-4.3-detour.toml`: reference [0, t, t], obstacle [0, 80, 80] of radius
50 m). Same RK4 with the virtual-force mode held over each 1 ms step.

`python3 benches/python/detour_plan.py [seconds]` prints the planned position at the end,
the largest planned acceleration and the closest planned approach to the sphere;
`tests/crosscheck.rs` compares them with skyform.
"""

import math
import sys

C1, C2, K_REP, RANGE, MIN_D, LIMIT = 1.0, 2.0, 50.0, 5.0, 0.1, 5.0
CENTER, RADIUS = (0.0, 80.0, 80.0), 50.0
DT = 1e-3


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def add(a, b):
    return [a[i] + b[i] for i in range(3)]


def mul(a, s):
    return [a[i] * s for i in range(3)]


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a):
    return math.sqrt(dot(a, a))


def reference(t):
    return [0.0, t, t], [0.0, 1.0, 1.0]


def push(p):
    """Obstacle repulsion: outward, magnitude k (1/X - 1/R)/X^2 within RANGE of the sphere."""
    d = sub(p, CENTER)
    n = norm(d)
    x = n - RADIUS
    if x >= RANGE or n == 0.0:
        return [0.0, 0.0, 0.0]
    x = max(x, MIN_D)
    return mul(d, K_REP * (1.0 / x - 1.0 / RANGE) / (x * x) / n)


def attraction(p, v, t):
    rp, rv = reference(t)
    e = sub(rp, p)
    n = norm(e)
    if n > LIMIT:
        e = mul(e, LIMIT / n)
    return add(mul(e, C1), mul(sub(rv, v), C2))


def iota(s, travel):
    """|iota| = |s|, iota perpendicular to s, along the travel direction (else z-hat)."""
    n = norm(s)
    if n == 0.0:
        return [0.0, 0.0, 0.0]
    u = mul(s, 1.0 / n)
    along = sub(travel, mul(u, dot(u, travel)))
    if norm(along) <= 1e-3 * norm(travel):
        z = [0.0, 0.0, 1.0]
        along = sub(z, mul(u, dot(u, z)))
    return mul(along, n / norm(along))


def gamma(p, v, t, on):
    s = push(p)
    g = add(s, attraction(p, v, t))
    if on:
        g = add(g, iota(s, reference(t)[1]))
    return g


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 100.0
    steps = int(round(seconds / DT))
    p, v = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    max_g, min_surface = 0.0, math.inf
    for k in range(steps):
        t = k * DT
        on = dot(attraction(p, v, t), push(p)) < 0.0

        def f(tt, pp, vv):
            return vv, gamma(pp, vv, tt, on)

        k1 = f(t, p, v)
        max_g = max(max_g, norm(k1[1]))
        min_surface = min(min_surface, norm(sub(p, CENTER)) - RADIUS)
        k2 = f(t + DT / 2, add(p, mul(k1[0], DT / 2)), add(v, mul(k1[1], DT / 2)))
        k3 = f(t + DT / 2, add(p, mul(k2[0], DT / 2)), add(v, mul(k2[1], DT / 2)))
        k4 = f(t + DT, add(p, mul(k3[0], DT)), add(v, mul(k3[1], DT)))
        p = [p[i] + DT / 6 * (k1[0][i] + 2 * k2[0][i] + 2 * k3[0][i] + k4[0][i]) for i in range(3)]
        v = [v[i] + DT / 6 * (k1[1][i] + 2 * k2[1][i] + 2 * k3[1][i] + k4[1][i]) for i in range(3)]
    print("x = %.12f, y = %.12f, z = %.12f" % tuple(p))
    print("max_planned_acceleration = %.12f, min_planned_surface = %.12f" % (max_g, min_surface))


if __name__ == "__main__":
    main()
