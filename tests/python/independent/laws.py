"""Control laws, vectorised over agents (rows). Equation numbers are the paper's; the
readings and guards are those of docs/scenarios.md and docs/errata.md."""

from __future__ import annotations

import math

import numpy as np


def sig(x, p):
    """sig(x)^p = |x|^p sign(x), element-wise."""
    return np.sign(x) * np.abs(x) ** p


_ONES3 = np.ones(3)
# V below this counts as 0 in the gains (V = ½‖E‖² underflows there anyway): keeps the
# power finite so that the gain times E = 0 is 0, without a masked branch. The caller
# (simulate.py) runs the laws under np.errstate(divide="ignore", invalid="ignore").
_V_TINY = 1e-300


def _rowdot(a, b):
    """Row-wise dot product of two (N, 3) arrays."""
    return (a * b) @ _ONES3


def _pt_surface(E, Edot, k, alpha, beta, eta, eps):
    """Ψ = k(αV^{-η/2} + βV^{η/2})E and its derivative, V = ½‖E‖² (eq 25, docs/errata.md).

    Ψ itself is continuous and 0 at E = 0; in Ψ̇ the negative powers are evaluated at
    max(‖E‖, ε_sing) (docs/scenarios.md `eps_sing`, the singularity guard).
    """
    V = 0.5 * _rowdot(E, E)
    Vs = np.maximum(V, _V_TINY)
    gain = alpha * Vs ** (-eta / 2) + beta * Vs ** (eta / 2)
    Psi = (k * gain)[:, None] * E
    Vg = np.maximum(V, 0.5 * eps * eps)
    lo, hi = Vg ** (-eta / 2), Vg ** (eta / 2)
    g = alpha * lo + beta * hi
    gp = (0.5 * eta) * (beta * hi - alpha * lo) / Vg
    Psidot = k * ((gp * _rowdot(E, Edot))[:, None] * E + g[:, None] * Edot)
    return Psi, Psidot


def _pt_reach(S, k, alpha, beta, eta, c_beta=1.0):
    """k(αV^{-η/2} + c βV^{η/2})S, V = ½‖S‖², 0 at S = 0 (eq 30 with c = 2^{η/2}, eq 53 with c = 1)."""
    V = np.maximum(0.5 * _rowdot(S, S), _V_TINY)
    return (k * (alpha * V ** (-eta / 2) + (c_beta * beta) * V ** (eta / 2)))[:, None] * S


def ptsmc_surface(c, E, Edot):
    """S = Ė + Ψ and Ψ̇ of the position loop (eq 25)."""
    k1 = math.pi / (2 * c["eta1"] * c["tc1"] * math.sqrt(c["alpha1"] * c["beta1"]))
    Psi, Psidot = _pt_surface(E, Edot, k1, c["alpha1"], c["beta1"], c["eta1"], c["eps_sing"])
    return Edot + Psi, Psidot


def ptsmc_position(c, S, Psidot, xi_dd, Pdot, Kdrag, G, Fhat):
    """Position PTSMC law U (eq 30 with errata 1: −ε_N sign(S))."""
    k2p = math.pi / (2 * c["eta2"] * c["tc2"] * math.sqrt(c["alpha2"] * c["beta2"]))
    reach = _pt_reach(S, k2p, c["alpha2"], c["beta2"], c["eta2"], 2.0 ** (c["eta2"] / 2))
    if c["boundary_layer"] is None:
        sw = np.sign(S)
    else:
        sw = np.clip(S / c["boundary_layer"], -1.0, 1.0)
    return -reach + xi_dd + Kdrag * Pdot + G - Psidot - Fhat - c["epsilon_n"] * sw


def ptsmc_attitude(c, EA, EAdot, Add):
    """Attitude PTSMC (eq 46–53), F_A = 0 (errata 9). Returns τ (angular acceleration)."""
    k3 = math.pi / (2 * c["eta3"] * c["tc3"] * math.sqrt(c["alpha3"] * c["beta3"]))
    k4p = math.pi / (2 * c["eta4"] * c["tc4"] * math.sqrt(c["alpha4"] * c["beta4"]))
    PsiA, PsiAdot = _pt_surface(EA, EAdot, k3, c["alpha3"], c["beta3"], c["eta3"], c["eps_sing"])
    SA = EAdot + PsiA
    return Add - PsiAdot - _pt_reach(SA, k4p, c["alpha4"], c["beta4"], c["eta4"])


def ftsmc(c, e, edot, guard_both=False):
    """Fixed-time SMC per axis (docs/scenarios.md, FTSMC): the part of ë the law prescribes.

    s = ė + k1 sig(e)^a + k2 sig(e)^b and ṡ = −k3 sig(s)^p − k4 sig(s)^q give
    ë = −(k1 a|e|^{a−1} + k2 b|e|^{b−1}) ė − k3 sig(s)^p − k4 sig(s)^q, with |e|^{a−1}
    evaluated at max(|e|, ε_sing). `guard_both` also evaluates the non-singular
    |e|^{b−1} at max(|e|, ε_sing), as skyform does (docs/crosscheck.md, finding 2).
    """
    s = edot + c["k1"] * sig(e, c["a"]) + c["k2"] * sig(e, c["b"])
    ae = np.maximum(np.abs(e), c["eps_sing"])
    be = ae if guard_both else np.abs(e)
    deriv = (c["k1"] * c["a"] * ae ** (c["a"] - 1.0) + c["k2"] * c["b"] * be ** (c["b"] - 1.0)) * edot
    if c["derivative_limit"] is not None:
        deriv = np.clip(deriv, -c["derivative_limit"], c["derivative_limit"])
    return -deriv - c["k3"] * sig(s, c["p"]) - c["k4"] * sig(s, c["q"])


class Rbf:
    """RBF estimate of f_z and its adaptive law (eq 13–14, 35; docs/scenarios.md `[controller.estimator]`)."""

    def __init__(self, cfg, pos):
        self.centers = cfg["centers"]  # (inputs, nodes)
        self.width = cfg["width"]
        self.inputs = cfg["inputs"]
        self.lr = cfg["learning_rate"]
        n = self.centers.shape[1]
        eta2, a2, b2, tc2 = pos["eta2"], pos["alpha2"], pos["beta2"], pos["tc2"]
        k2 = math.pi / (eta2 * tc2 * math.sqrt(a2 * b2))
        C = (2 + eta2) / (1 + eta2)
        upsilon = k2 ** (2 / (2 - eta2)) / 2
        self.c_w = cfg["c_w"] if cfg["c_w"] is not None else (
            0.5 ** (1 + eta2 / 2) * k2 * 2 ** (eta2 / 2) * b2 * C * n ** (eta2 / 2))
        self.leak = cfg["leakage"] if cfg["leakage"] is not None else a2 * upsilon
        self.power = 1.0 + eta2
        self.n = n

    def features(self, ez, ezdot, sz):
        cols = {"ez": ez, "ez_dot": ezdot, "sz": sz}
        I = np.stack([cols[k] for k in self.inputs], axis=1)  # (N, inputs)
        d = I[:, :, None] - self.centers[None, :, :]
        return np.exp(-(d * d).sum(axis=1) / (2 * self.width ** 2))  # (N, nodes)

    def wdot(self, W, h, sz):
        return self.lr * h * sz[:, None] - self.c_w * sig(W, self.power) - self.leak * W


def extract(U, mass, yaw_d, guard):
    """Thrust and desired attitude (eq 11–12, errata 2) with the u_z floor
    (docs/scenarios.md `[controller.guard]`).

    Returns T (N,), A_d (N, 3), guarded (N,) bool, infeasible (N,) bool.
    """
    uz = U[:, 2]
    Ug = U.copy()
    if guard["uz_floor"]:
        Ug[:, 2] = np.maximum(uz, guard["uz_min"])
    guarded = Ug[:, 2] != uz
    infeasible = uz <= 0.0  # on the command as written, before the guard (docs/outputs.md)
    T = mass * np.sqrt(_rowdot(Ug, Ug))
    sy, cy = math.sin(yaw_d), math.cos(yaw_d)
    Ad = np.empty_like(U)
    Ad[:, 0] = np.arcsin(np.minimum(np.maximum(mass * (Ug[:, 0] * sy - Ug[:, 1] * cy) / T, -1.0), 1.0))
    Ad[:, 1] = np.arctan2(Ug[:, 0] * cy + Ug[:, 1] * sy, Ug[:, 2])
    Ad[:, 2] = yaw_d
    return T, Ad, guarded, infeasible
