"""The APF formation planner with virtual force (eq 15–22; docs/scenarios.md `[planner]`,
docs/encounters.md for `keep-right`), vectorised over agents.

The pairwise terms are (N, N, 3) arrays and the obstacle terms (N, K, 3) arrays: no Python
loop over agents or obstacles. The caller (simulate.py) runs the whole module under
`np.errstate(divide="ignore", invalid="ignore")`: the divisions below are masked afterwards.
"""

from __future__ import annotations

import numpy as np

_Z = np.array([0.0, 0.0, 1.0])
_X = np.array([1.0, 0.0, 0.0])
# Two vectors count as parallel when the sine of their angle is below `parallel_tol`
# (docs/scenarios.md says "when ξ̇ʳ ∥ ς" without a tolerance; see docs/crosscheck.md).


def _norm(v):
    return np.sqrt((v * v).sum(axis=-1))


def _push(X, k, R):
    """|φ'(X)| = k(1/X − 1/R)/X² for 0 < X ≤ R, else 0 (eq 17 with errata 3)."""
    m = k * (1.0 / X - 1.0 / R) / (X * X)
    return np.where((X > 0.0) & (X <= R), m, 0.0)


def pairs(xi, k, R, min_distance, same=None):
    """The inter-agent geometry: D_ij = ξ_i − ξ_j (N, N, 3), X_ij = ‖D_ij‖ (∞ on the
    diagonal and between agents of different worlds, `same` False) and
    |φ'(max(X_ij, X_min))| for 0 < X_ij < R, else 0 (docs/model.md §3.3–§3.4)."""
    D = xi[:, None, :] - xi[None, :, :]
    X = _norm(D)
    np.fill_diagonal(X, np.inf)
    if same is not None:
        X = np.where(same, X, np.inf)
    m = np.where((X > 0.0) & (X < R), _push(np.maximum(X, min_distance), k, R), 0.0)
    return D, X, m


def inter_agent(D, X, m):
    """ς_i (eq 18–19): Σ_j |φ'| (ξ_i − ξ_j)/‖ξ_i − ξ_j‖ over j ≠ i within R."""
    return np.where((m > 0)[..., None], D * (m / X)[..., None], 0.0).sum(axis=1)


def obstacles(own, centres, radii, mine, k, R, min_distance):
    """ς_{i,o} (eq 20–22), summed over the spheres: along the outward normal, X = distance
    to the sphere; inside (or closer than `min_distance` to) a sphere X = `min_distance`
    (docs/scenarios.md), still outward. `mine` (N, K): the sphere is in the agent's world."""
    if radii.size == 0:
        return None
    r = own[:, None, :] - centres[None, :, :]
    d = _norm(r)
    X = np.maximum(d - radii[None, :], min_distance)
    near = (X <= R) & mine
    if not near.any():
        return None
    m = np.where(near, _push(X, k, R) / d, 0.0)
    return (r * m[..., None]).sum(axis=1)  # None above: no sphere within range


def _unit_perp(v, s_hat, tol):
    """(v ⊥ ŝ)/‖v ⊥ ŝ‖ per row and a mask of the rows where v is not parallel to ŝ."""
    p = v - (v * s_hat).sum(axis=1)[:, None] * s_hat
    n = _norm(p)
    ok = n > tol * np.maximum(_norm(v), 1e-300)
    return p / n[:, None], ok


def _perp_or(v, s_hat, tol, fallback):
    """v ⊥ ŝ normalised, the fallback direction (rows of (N, 3)) where v ∥ ŝ."""
    d, ok = _unit_perp(v, s_hat, tol)
    return np.where(ok[:, None], d, fallback)


def _z_perp(s_hat, tol):
    """ẑ ⊥ ŝ normalised, x̂ where ŝ ∥ ẑ."""
    n = s_hat.shape[0]
    return _perp_or(np.broadcast_to(_Z, (n, 3)), s_hat, tol, _X)


def _angle_below(a, b, limit):
    """∠(a, b) < limit, false where a or b is 0."""
    na, nb = _norm(a), _norm(b)
    ok = (na > 0) & (nb > 0)
    cosang = np.where(ok, (a * b).sum(axis=1) / (na * nb), -1.0)
    return ok & (np.arccos(np.minimum(np.maximum(cosang, -1.0), 1.0)) < limit)


def trigger(rule, sigma, vel_d, attraction, limit):
    """Whether the virtual force of one kind fires (docs/scenarios.md, the rules table)."""
    if rule == "paper":
        return _angle_below(vel_d, sigma, limit)
    if rule == "head-on":
        return _angle_below(vel_d, -sigma, limit)
    return (attraction * sigma).sum(axis=1) < 0.0  # detour, keep-right's obstacles


def direction(cfg, kind, sigma, vel_r):
    """(ι's unit direction per row, ‖ς‖) for one kind of repulsion ("agent"/"obstacle")."""
    tol = cfg["parallel_tol"]
    rule = cfg["rule"]
    ns = _norm(sigma)
    s_hat = sigma / np.where(ns > 0, ns, 1.0)[:, None]
    if rule == "paper":
        cross = np.column_stack([sigma[:, 1], -sigma[:, 0], np.zeros_like(ns)])  # ς × ẑ
        alt = np.column_stack([np.zeros_like(ns), sigma[:, 2], -sigma[:, 1]])  # ς × x̂
        use_alt = _norm(cross) <= tol * np.maximum(ns, 1e-300)
        d = np.where(use_alt[:, None], alt, cross)
        return d / _norm(d)[:, None], ns
    if rule == "head-on":
        return _z_perp(s_hat, tol), ns
    # detour, and keep-right's obstacle slide
    if kind == "obstacle":
        fb = _z_perp(s_hat, tol)
    else:
        c = np.column_stack([sigma[:, 1], -sigma[:, 0], np.zeros_like(ns)])
        cn = _norm(c)
        fb = np.where((cn > 0)[:, None], c / cn[:, None], _X)
    d = _perp_or(vel_r, s_hat, tol, fb)
    if rule == "keep-right" and kind == "obstacle" and cfg["obstacle_slide"] == "fade":
        # K4: ‖ς_o‖ min(1, 1 − ς̂_o·t̂), t̂ the reference's unit travel direction
        nv = _norm(vel_r)
        t_hat = vel_r / np.where(nv > 0, nv, 1.0)[:, None]
        ns = ns * np.minimum(1.0, 1.0 - (s_hat * t_hat).sum(axis=1))
    return d, ns


def keep_right_inter(cfg, D, X, m, xid, attraction):
    """keep-right's inter-agent ι (docs/encounters.md K1–K3): Σ_j gate_ij ‖ς_ij‖ r̂_ij with
    r̂_ij = ĥ_ij × ẑ/‖ĥ_ij × ẑ‖ (ĥ_ij × x̂ when j is straight above or below i), ĥ_ij the unit
    vector from i to j. Returns (active per agent, ι)."""
    within = m > 0
    H = -D / X[..., None]  # ĥ_ij; the diagonal (X = ∞) is 0
    r = np.stack([H[..., 1], -H[..., 0], np.zeros_like(X)], axis=-1)  # ĥ × ẑ
    rn = _norm(r)
    vertical = rn <= cfg["parallel_tol"]
    alt = np.stack([np.zeros_like(X), H[..., 2], -H[..., 1]], axis=-1)  # ĥ × x̂
    r = np.where(vertical[..., None], alt, r)
    r = r / np.where(within, _norm(r), 1.0)[..., None]
    if cfg["gate"] == "always":
        gate = within
    else:
        closing = (D * (xid[:, None, :] - xid[None, :, :])).sum(axis=-1) < 0.0
        pressing = (attraction[:, None, :] * H).sum(axis=-1) > 0.0
        gate = within & (closing | pressing)
    iota = np.where(gate[..., None], r * m[..., None], 0.0).sum(axis=1)
    return gate.any(axis=1), iota


def attraction(cfg, xi, xid, xr, xrd):
    """c₁(ξ_r − ξ_d) + c₂(ξ̇_r − ξ̇_d), the position part capped at c₁·limit if set."""
    e = xr - xi
    L = cfg["attraction_limit"]
    if L is not None:
        ne = _norm(e)
        e = e * np.where(ne > L, L / ne, 1.0)[:, None]
    return cfg["c1"] * e + cfg["c2"] * (xrd - xid)


def planner_accel(cfg, xi, xid, xr, xrd, obst, held=None):
    """Γ_i of eq 16 for every agent; returns (Γ, parts).

    `parts` holds ς ("s_a" inter-agent, "s_o" obstacles), the triggers ("on_a", "on_o")
    and ι ("i_a", "i_o"); None stands for zero (nothing within range, nothing active).
    Entries of `held` (computed at the step start) replace the ones computed here; a held
    trigger is used with the ι computed here.
    """
    held = held or {}
    N = xi.shape[0]
    att = attraction(cfg, xi, xid, xr, xrd)
    rule = cfg["rule"]
    p = {}
    if "s_a" not in held or (rule == "keep-right" and "i_a" not in held):
        D, X, m = pairs(xi, cfg["k_rep"], cfg["range"], cfg["min_distance"], cfg.get("same"))
        if not (m > 0).any():
            D = None
    p["s_a"] = held["s_a"] if "s_a" in held else (None if D is None else inter_agent(D, X, m))
    p["s_o"] = held["s_o"] if "s_o" in held else obstacles(xi, *obst, cfg["k_rep"], cfg["range"],
                                                          cfg["min_distance"])
    off = np.zeros(N, bool)
    for kind, s_key, on_key, i_key, thr in (("agent", "s_a", "on_a", "i_a", cfg["alpha"]),
                                            ("obstacle", "s_o", "on_o", "i_o", cfg["beta"])):
        sigma = p[s_key]
        if i_key in held:  # the whole virtual force held from the step start
            p[on_key], p[i_key] = held[on_key], held[i_key]
            continue
        p[on_key], p[i_key] = off, None
        if sigma is None or not cfg["vf_enabled"]:
            continue
        if kind == "agent" and rule == "keep-right":
            p[on_key], p[i_key] = keep_right_inter(cfg, D, X, m, xid, att)
            continue
        on = held[on_key] if on_key in held else trigger(rule, sigma, xid, att, thr)
        on = on & (_norm(sigma) > 0)
        if on.any():
            d, mag = direction(cfg, kind, sigma, xrd)
            p[on_key], p[i_key] = on, np.where(on[:, None], d * mag[:, None], 0.0)
    if rule in ("paper", "head-on"):
        on = p["on_a"] | p["on_o"]
        if on.any():
            att = np.where(on[:, None], 0.0, att)  # c1 = c2 = 0 while active
    for key in ("s_a", "s_o", "i_a", "i_o"):
        if p[key] is not None:
            att = att + p[key]
    return att, p
