"""The APF formation planner with virtual force (eq 15–22, spec §3), vectorised.

All agents at once: the pairwise repulsion is one (N, N, 3) array.
"""

from __future__ import annotations

import numpy as np

_Z = np.array([0.0, 0.0, 1.0])
_X = np.array([1.0, 0.0, 0.0])
# Two vectors count as parallel when the sine of their angle is below `parallel_tol`
# (docs/scenarios.md says "when ξ̇ʳ ∥ ς" without a tolerance; see docs/crosscheck.md).


def _norm(v):
    return np.sqrt(np.einsum("...k,...k->...", v, v))


def _push(X, k, R):
    """|φ'(X)| = k(1/X − 1/R)/X² for 0 < X ≤ R, else 0 (eq 17 with errata 3)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        m = k * (1.0 / X - 1.0 / R) / (X * X)
    return np.where((X > 0.0) & (X <= R), m, 0.0)


def inter_agent(own, others, k, R):
    """ς_i (eq 18–19): Σ_j |φ'| (ξ_i − ξ_j)/‖ξ_i − ξ_j‖ over j ≠ i within R.

    `own` are the positions the forces act on, `others` the neighbours' positions (the
    caller passes the start-of-step positions for the neighbours: docs/reliability.md).
    """
    D = own[:, None, :] - others[None, :, :]
    X = _norm(D)
    np.fill_diagonal(X, np.inf)
    m = _push(X, k, R)
    with np.errstate(invalid="ignore", divide="ignore"):
        f = np.where((m > 0)[..., None], D * (m / X)[..., None], 0.0)
    return f.sum(axis=1)


def obstacles(own, obst, k, R, min_distance):
    """ς_{i,o} (eq 20–22): along the outward normal, X = distance to the sphere.

    Inside (or closer than `min_distance` to) a sphere the distance used is
    `min_distance` (docs/scenarios.md), still outward (spec §3 [choice]).
    """
    total = np.zeros_like(own)
    for centre, radius in obst:
        r = own - centre[None, :]
        d = _norm(r)
        X = np.maximum(d - radius, min_distance)
        m = _push(X, k, R)
        total += np.where((m > 0)[:, None], r * (m / d)[:, None], 0.0)
    return total


def _unit_perp(v, s_hat, tol):
    """Component of v perpendicular to the unit vector s_hat, normalised; None-mask where ∥."""
    p = v - np.einsum("ik,ik->i", v, s_hat)[:, None] * s_hat
    n = _norm(p)
    vn = _norm(v)
    ok = n > tol * np.maximum(vn, 1e-300)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = p / n[:, None]
    return u, ok


def _angle_below(a, b, limit):
    """∠(a, b) < limit, false where a or b is 0."""
    na, nb = _norm(a), _norm(b)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosang = np.einsum("ik,ik->i", a, b) / (na * nb)
    ok = (na > 0) & (nb > 0)
    return ok & (np.arccos(np.clip(np.where(ok, cosang, -1.0), -1.0, 1.0)) < limit)


def virtual_force(rule, sigma, vel_d, attraction, vel_r, threshold, kind, active=None, tol=1e-9):
    """(active, ι) for one kind of repulsion ("agent" or "obstacle"); spec §3, docs/scenarios.md.

    `active`, when given, is the trigger decided at the step start."""
    trig = active
    N = sigma.shape[0]
    ns = _norm(sigma)
    has = ns > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        s_hat = np.where(has[:, None], sigma / ns[:, None], 0.0)
    if rule == "paper":
        active = _angle_below(vel_d, sigma, threshold)
        cross = np.cross(sigma, _Z)
        cn = _norm(cross)
        alt = np.cross(sigma, _X)
        use_alt = cn <= tol * np.maximum(ns, 1e-300)
        d = np.where(use_alt[:, None], alt, cross)
        with np.errstate(invalid="ignore", divide="ignore"):
            d = d / _norm(d)[:, None]
    elif rule == "head-on":
        active = _angle_below(vel_d, -sigma, threshold)
        d, ok = _unit_perp(np.tile(_Z, (N, 1)), s_hat, tol)
        d = np.where(ok[:, None], d, _X)
    elif rule == "detour":
        active = has & (np.einsum("ik,ik->i", attraction, sigma) < 0.0)
        d, ok = _unit_perp(vel_r, s_hat, tol)
        if kind == "obstacle":
            fb, fok = _unit_perp(np.tile(_Z, (N, 1)), s_hat, tol)
            fb = np.where(fok[:, None], fb, _X)
        else:
            c = np.cross(sigma, _Z)
            cn = _norm(c)
            with np.errstate(invalid="ignore", divide="ignore"):
                fb = np.where((cn > 0)[:, None], c / cn[:, None], _X)
        d = np.where(ok[:, None], d, fb)
    else:
        raise ValueError(rule)
    active = (active if trig is None else trig) & has
    iota = np.where(active[:, None], d * ns[:, None], 0.0)
    return active, iota


def planner_accel(cfg, xi, xid, nbr, xr, xrd, obst, held=None):
    """Γ_i of eq 16 for every agent; returns (Γ, parts).

    `parts` holds ς (inter-agent, obstacles), the virtual-force flags and ι. Entries of
    `held` (parts computed at the step start) replace the ones computed here.
    """
    held = held or {}
    e = xr - xi
    if cfg["attraction_limit"] is not None:
        L = cfg["attraction_limit"]
        ne = _norm(e)
        with np.errstate(invalid="ignore", divide="ignore"):
            scale = np.where(ne > L, L / ne, 1.0)
        pos = cfg["c1"] * e * scale[:, None]
    else:
        pos = cfg["c1"] * e
    attraction = pos + cfg["c2"] * (xrd - xid)
    p = {}
    p["s_a"] = held["s_a"] if "s_a" in held else inter_agent(xi, nbr, cfg["k_rep"], cfg["range"])
    p["s_o"] = held["s_o"] if "s_o" in held else obstacles(xi, obst, cfg["k_rep"], cfg["range"],
                                                          cfg["min_distance"])
    N = xi.shape[0]
    zero_on, zero_i = np.zeros(N, bool), np.zeros_like(xi)
    for kind, s_key, on_key, i_key, thr in (("agent", "s_a", "on_a", "i_a", cfg["alpha"]),
                                            ("obstacle", "s_o", "on_o", "i_o", cfg["beta"])):
        if i_key in held:  # the whole virtual force held from the step start
            p[on_key], p[i_key] = held[on_key], held[i_key]
        elif not cfg["vf_enabled"]:
            p[on_key], p[i_key] = zero_on, zero_i
        else:
            on, iota = virtual_force(cfg["rule"], p[s_key], xid, attraction, xrd, thr, kind,
                                     held.get(on_key), cfg.get("parallel_tol", 1e-9))
            p[on_key], p[i_key] = on, iota
    if cfg["rule"] in ("paper", "head-on"):
        attraction = np.where((p["on_a"] | p["on_o"])[:, None], 0.0, attraction)  # c1 = c2 = 0
    return attraction + p["s_a"] + p["s_o"] + p["i_a"] + p["i_o"], p
