#!/usr/bin/env python3
"""Pure-Python reference of skyform's single-agent step, for a speed ratio.

The same closed loop as `benches/sim.rs::single_rbf_ptsmc_1000_steps` and the
`rbf-ptsmc` variant of `scenarios/paper-4.2.toml`: paper model, helix reference, position and attitude PTSMC with the u_z floor,
command filter, RBF estimate of f_z = 1 + 0.5 sin t, RK4 with zero-order hold, dt = 1 ms.
Written the way a Python simulator is (floats and the math module, no numpy: for
3-vectors numpy's per-call overhead is larger than the arithmetic).

    python3 benches/python/ptsmc_single.py [seconds]

prints the state at the end (to compare with `skyform run`) and quadrotor-steps/s.
"""
import math
import sys
import time

M, G, DRAG = 1.1, 9.81, 0.1 / 1.1
DT = 1e-3
# position PTSMC
TC1, TC2, A1, B1, A2, B2, E1, E2, EPS_N = 0.5, 5.0, 2.0, 2.0, 1.0, 2.0, 0.35, 0.35, 0.2
# attitude PTSMC
TC3, TC4, A3, B3, A4, B4, E3, E4 = 1.0, 0.5, 50.0, 150.0, 100.0, 200.0, 0.25, 0.15
EPS = 1e-6
OMEGA = 40.0
UZ_MIN = 1.0
CENTERS = [(-6.0, -4.0, -8.0), (-3.0, -2.0, -4.0), (0.0, 0.0, 0.0), (3.0, 2.0, 4.0), (6.0, 4.0, 8.0)]
WIDTH = 8.0
K1 = math.pi / (2 * E1 * TC1 * math.sqrt(A1 * B1))
K2P = math.pi / (2 * E2 * TC2 * math.sqrt(A2 * B2))
K3 = math.pi / (2 * E3 * TC3 * math.sqrt(A3 * B3))
K4P = math.pi / (2 * E4 * TC4 * math.sqrt(A4 * B4))
K2 = math.pi / (E2 * TC2 * math.sqrt(A2 * B2))
UPS = K2 ** (2 / (2 - E2)) / 2
CW = 0.5 ** (1 + E2 / 2) * K2 * 2 ** (E2 / 2) * B2 * (2 + E2) / (1 + E2) * 5 ** (E2 / 2)
LEAK = A2 * UPS


def norm(v):
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def gain(n, a, b, eta):
    if n == 0.0:
        return 0.0
    p = (0.5 * n * n) ** (eta / 2)
    return a / p + b * p


def psi(e, k, a, b, eta):
    g = k * gain(norm(e), a, b, eta)
    return [g * x for x in e]


def psi_dot(e, ed, k, a, b, eta):
    n = max(norm(e), EPS)
    v = 0.5 * n * n
    h = eta / 2
    p = v ** h
    g = a / p + b * p
    gp = h * (b * p - a / p) / v
    edot = e[0] * ed[0] + e[1] * ed[1] + e[2] * ed[2]
    return [k * (gp * edot * e[i] + g * ed[i]) for i in range(3)]


def sign(x):
    return (x > 0) - (x < 0)


def reference(t):
    s, c = math.sin(0.5 * t), math.cos(0.5 * t)
    return [c, s, 0.5 * t], [-0.5 * s, 0.5 * c, 0.5], [-0.25 * c, -0.25 * s, 0.0]


def thrust_dir(a):
    sf, cf = math.sin(a[0]), math.cos(a[0])
    st, ct = math.sin(a[1]), math.cos(a[1])
    sp, cp = math.sin(a[2]), math.cos(a[2])
    return [cp * st * cf + sp * sf, sp * st * cf - cp * sf, ct * cf]


def control(t, x):
    """Controller at the start of a step: thrust, tau, A_d and the RBF drive (held)."""
    p, v, att, w, xf, vf, wts = x[0:3], x[3:6], x[6:9], x[9:12], x[12:15], x[15:18], x[18:23]
    pd, vd, ad = reference(t)
    e = [p[i] - pd[i] for i in range(3)]
    ed = [v[i] - vd[i] for i in range(3)]
    ps = psi(e, K1, A1, B1, E1)
    s = [ed[i] + ps[i] for i in range(3)]
    inp = (e[2], ed[2], s[2])
    h = [math.exp(-sum((inp[j] - c[j]) ** 2 for j in range(3)) / (2 * WIDTH * WIDTH)) for c in CENTERS]
    fhat = sum(wts[j] * h[j] for j in range(5))
    c2 = 2 ** (E2 / 2)
    rg = K2P * gain(norm(s), A2, c2 * B2, E2)
    pdot = psi_dot(e, ed, K1, A1, B1, E1)
    u = [-rg * s[i] + ad[i] + DRAG * v[i] + (G if i == 2 else 0.0) - pdot[i] - (fhat if i == 2 else 0.0)
         - EPS_N * sign(s[i]) for i in range(3)]
    u[2] = max(u[2], UZ_MIN)
    T = M * norm(u)
    roll = math.asin(max(-1.0, min(1.0, M * (-u[1]) / T)))
    pitch = math.atan2(u[0], u[2])
    cmd = [roll, pitch, 0.0]
    acc_f = [OMEGA * OMEGA * (cmd[i] - xf[i]) - 2 * OMEGA * vf[i] for i in range(3)]
    ea = [att[i] - xf[i] for i in range(3)]
    eda = [w[i] - vf[i] for i in range(3)]
    pa = psi(ea, K3, A3, B3, E3)
    sa = [eda[i] + pa[i] for i in range(3)]
    ra = K4P * gain(norm(sa), A4, B4, E4)
    pda = psi_dot(ea, eda, K3, A3, B3, E3)
    tau = [acc_f[i] - pda[i] - ra * sa[i] for i in range(3)]
    drive = [hj * s[2] for hj in h]
    return T, tau, cmd, drive


def deriv(t, x, T, tau, cmd, drive):
    v, att, w, xf, vf, wts = x[3:6], x[6:9], x[9:12], x[12:15], x[15:18], x[18:23]
    d = thrust_dir(att)
    fz = 1.0 + 0.5 * math.sin(t)
    acc = [T / M * d[i] - DRAG * v[i] + (fz - G if i == 2 else 0.0) for i in range(3)]
    accf = [OMEGA * OMEGA * (cmd[i] - xf[i]) - 2 * OMEGA * vf[i] for i in range(3)]
    dw = [drive[j] - CW * abs(wts[j]) ** (1 + E2) * sign(wts[j]) - LEAK * wts[j] for j in range(5)]
    return list(v) + acc + list(w) + list(tau) + list(vf) + accf + dw


def main():
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 2.0
    steps = int(round(seconds / DT))
    x = [0.0] * 23
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * DT
        T, tau, cmd, drive = control(t, x)
        k1 = deriv(t, x, T, tau, cmd, drive)
        k2 = deriv(t + DT / 2, [x[i] + DT / 2 * k1[i] for i in range(23)], T, tau, cmd, drive)
        k3 = deriv(t + DT / 2, [x[i] + DT / 2 * k2[i] for i in range(23)], T, tau, cmd, drive)
        k4 = deriv(t + DT, [x[i] + DT * k3[i] for i in range(23)], T, tau, cmd, drive)
        x = [x[i] + DT / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]) for i in range(23)]
    el = time.perf_counter() - t0
    print("t = %.3f s: x = %.12f, y = %.12f, z = %.12f" % (steps * DT, x[0], x[1], x[2]))
    print("%d steps in %.3f s: %.0f quadrotor-steps/s" % (steps, el, steps / el))


if __name__ == "__main__":
    main()
