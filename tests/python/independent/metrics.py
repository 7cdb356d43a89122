"""The numbers of skyform's summary.json, computed from a `Run`'s own every-step arrays
(docs/outputs.md, docs/glossary.md "Results", docs/scenarios.md `[metrics]`).

Every function is vectorised over time and agents. Where docs/outputs.md leaves a detail
open, `READING` names the choice; docs/crosscheck.md ("Metrics") says which choices agree
with skyform and how that was found.
"""

from __future__ import annotations

import numpy as np

# How the details docs/outputs.md leaves open are read (docs/crosscheck.md, "Metrics").
# The values are the readings that agree with skyform; the alternatives are kept so that
# the tests can show which readings the comparison tells apart.
READING = dict(
    after=">",            # "after the bound": t > bound (">") or t ≥ bound (">=")
    window="closed",      # steady window [a, b]: both ends included ("closed") or [a, b) ("half-open")
    stall_speed="along",  # "barely moving": ξ̇_d·t̂ ("along") or ‖ξ̇_d‖ ("norm") below stall_fraction·‖ξ̇_r‖
    stall_span="count",   # a stretch's length: samples × dt ("count") or last − first sample time ("span")
)


def _norm(v):
    return np.sqrt((v * v).sum(axis=-1))


def settling_time(e, t, tol):
    """Per column of e (steps, ...): the last time |e| > tol; 0 if never; None (nan) if
    still above at the last sample (docs/outputs.md `settling_time`)."""
    above = np.abs(e) > tol
    n = above.shape[0]
    last = n - 1 - np.argmax(above[::-1], axis=0)
    out = np.where(above.any(axis=0), t[last], 0.0)
    return np.where(above[-1], np.nan, out)


def settling_band(e, t, tol, eps):
    """The settling times skyform may report if its error differs from e (steps, N, 3) by
    at most eps per sample: per agent and axis (earliest, latest, null possible, null
    required), from the last samples above tol + eps and above tol − eps."""
    a = np.abs(e)
    n = a.shape[0]

    def last_above(thr):
        above = a > thr
        idx = n - 1 - np.argmax(above[::-1], axis=0)
        return np.where(above.any(axis=0), t[idx], 0.0)

    lo, hi = last_above(tol + eps), last_above(tol - eps)
    return [[(float(lo[i, k]), float(hi[i, k]), bool(a[-1, i, k] > tol - eps), bool(a[-1, i, k] > tol + eps))
             for k in range(e.shape[2])] for i in range(e.shape[1])]


def _after(t, bound, reading):
    return t > bound if reading["after"] == ">" else t >= bound


def _max_where(x, mask):
    """max of x over the steps where mask (steps,) holds; nan if none."""
    if not mask.any():
        return np.full(x.shape[1:], np.nan)
    return x[mask].max(axis=0)


def axis_metrics(e, t, tol, bound, reading=READING):
    """settling_time, max_abs, max_abs_after_bound, rms per agent and axis, (N, 3) each."""
    a = np.abs(e)
    return dict(settling_time=settling_time(e, t, tol), max_abs=a.max(axis=0),
                max_abs_after_bound=_max_where(a, _after(t, bound, reading)),
                rms=np.sqrt((e * e).mean(axis=0)))


def ptsmc_bounds(su):
    """bounds.position and bounds.attitude: T_c1 + T_c2, T_c3 + T_c4 (PTSMC)."""
    p, a = su.position, su.attitude
    if p["kind"] != "ptsmc" or a["kind"] != "ptsmc":
        raise ValueError("independent: metrics bounds only for PTSMC")
    return p["tc1"] + p["tc2"], a["tc3"] + a["tc4"]


def tracking(run, reading=READING):
    """The per-agent tracking numbers of summary.json, each an array over agents (and axes)."""
    su, s = run.su, run.steps
    t = s["t"]
    m = su.metrics
    bp, ba = ptsmc_bounds(su)
    E = s["P"] - s["xd"]
    out = dict(bounds=(bp, ba),
               position=axis_metrics(E, t, m["position_tol"], bp, reading),
               attitude=axis_metrics(s["A"] - s["xf"], t, m["attitude_tol"], ba, reading),
               attitude_raw=axis_metrics(s["A"] - s["Ad"], t, m["attitude_tol"], ba, reading))
    tilt = np.maximum(np.abs(s["A"][..., 0]), np.abs(s["A"][..., 1]))
    out["max_tilt_after_bound"] = _max_where(tilt, _after(t, bp, reading))
    out["peak_thrust"] = s["T"].max(axis=0)
    out["peak_thrust_after_1s"] = _max_where(s["T"], _after(t, 1.0, reading))
    out["peak_tau"] = np.abs(s["tau"]).max(axis=0)
    out["peak_tau_after_bound"] = _max_where(np.abs(s["tau"]).max(axis=2), _after(t, ba, reading))
    out["tau_variation_per_s"] = np.abs(np.diff(s["tau"], axis=0)).sum(axis=0) / t[-1]
    a, b = m["steady_window"]
    win = (t >= a) & ((t <= b) if reading["window"] == "closed" else (t < b))
    out["steady_max_abs_ez"] = _max_where(np.abs(E[..., 2]), win)
    d = s["fz_hat"] - s["fz"]
    out["fz_estimate_rms_error"] = np.sqrt((d * d).mean(axis=0))
    out["max_abs_weight"] = s["w_max"].max(axis=0)
    out["guarded_steps"] = s["guarded"].sum(axis=0)
    out["infeasible_steps"] = s["infeasible"].sum(axis=0)
    return out


def _runs(flag):
    """(start, end) index pairs of the stretches where flag (steps,) is true, end inclusive."""
    f = np.concatenate([[False], flag, [False]])
    d = np.diff(f.astype(np.int8))
    return np.nonzero(d == 1)[0], np.nonzero(d == -1)[0] - 1


def longest_run(flag, t, dt, reading=READING):
    """Per agent: the longest stretch of consecutive steps with flag (steps, N), in s."""
    out = np.zeros(flag.shape[1])
    for i in range(flag.shape[1]):
        s, e = _runs(flag[:, i])
        if s.size:
            out[i] = ((e - s + 1) * dt if reading["stall_span"] == "count" else t[e] - t[s]).max()
    return out


def along_lag(run):
    """(lag, ‖ξ̇_r‖), each (steps, N): the plan's lag behind its reference along the
    reference's direction of travel t̂ = ξ̇_r/‖ξ̇_r‖ (m; 0 where the reference is at rest)."""
    s = run.steps
    vr = s["xrv"]
    speed = _norm(vr)
    t_hat = vr / np.where(speed > 0, speed, 1.0)[..., None]
    return ((s["xr"] - s["xd"]) * t_hat).sum(axis=-1), speed


def stalled(run, reading=READING):
    """(steps, N): the plan lags its reference along the direction of travel by more than
    `stall_lag` while barely moving (speed below `stall_fraction` of the reference's)."""
    s, m = run.steps, run.su.metrics
    lag, speed_r = along_lag(run)
    vr = s["xrv"]
    t_hat = vr / np.where(speed_r > 0, speed_r, 1.0)[..., None]
    v = _norm(s["xdv"]) if reading["stall_speed"] == "norm" else (s["xdv"] * t_hat).sum(axis=-1)
    return (speed_r > 0) & (lag > m["stall_lag"]) & (v < m["stall_fraction"] * speed_r)


def _surface_distances(X, su):
    """Distance of X (steps, N, 3) to each obstacle sphere's surface, (steps, N, K)."""
    C = np.array([c for c, _ in su.obstacles], float).reshape(-1, 3)
    R = np.array([r for _, r in su.obstacles], float)
    return _norm(X[:, :, None, :] - C[None, None]), R


def formation(run, reading=READING):
    """The formation numbers of summary.json (with a planner), each an array over agents
    (obstacle distances (N, K)); min_agent_distance is nan where skyform writes null."""
    su, s = run.su, run.steps
    m, t = su.metrics, s["t"]
    out = {}
    near_obstacle = np.zeros(s["P"].shape[:2], bool)
    if su.obstacles:
        dc, R = _surface_distances(s["P"], su)
        out["min_obstacle_center_distance"] = dc.min(axis=0)
        out["min_obstacle_surface_distance"] = (dc - R).min(axis=0)
        dp = _surface_distances(s["xd"], su)[0] - R
        out["min_planned_surface_distance"] = dp.min(axis=0)
        near_obstacle = (dp < m["pair_range"]).any(axis=2)
    if su.n_agents > 1:
        dmin = np.full(su.n_agents, np.inf)
        for i in range(su.n_agents):  # pair by pair: (steps, N, N) would not fit for large N
            d = _norm(s["P"] - s["P"][:, i:i + 1])
            d[:, i] = np.inf
            dmin[i] = d.min()
        out["min_agent_distance"] = np.where(dmin < m["pair_range"], dmin, np.nan)
        out["separation_violation"] = np.nan_to_num(out["min_agent_distance"], nan=np.inf) < m["safety_distance"]
    out["max_planned_acceleration"] = s["gamma"].max(axis=0)
    off = _norm(s["xd"] - s["xr"])
    out["final_plan_offset"], out["max_plan_offset"] = off[-1], off.max(axis=0)
    stall = stalled(run, reading)
    out["longest_stall"] = longest_run(stall, t, su.dt, reading)
    out["stuck"] = out["longest_stall"] > m["stuck_time"]
    away = (off > m["capture_distance"]) & ~stall & ~near_obstacle
    out["capture_duration"] = longest_run(away, t, su.dt, reading)
    out["captured"] = out["capture_duration"] > m["capture_time"]
    out["vf_steps"] = (s["vf_inter"] | s["vf_obstacle"]).sum(axis=0)
    lag, speed = along_lag(run)
    out["final_delay"] = np.where(speed[-1] > 0, lag[-1] / np.where(speed[-1] > 0, speed[-1], 1.0), 0.0)
    out["path_length"] = _norm(np.diff(s["P"], axis=0)).sum(axis=0)
    out["reference_length"] = _norm(np.diff(s["xr"], axis=0)).sum(axis=0)
    return out


def vf_activations(run, merge_gap=0.5):
    """Every virtual-force activation {agent, kind, start, end} (docs/outputs.md): stretches of
    the flag from the first sample on to the first sample off (`READING`-independent: found
    by comparison, docs/crosscheck.md), merged when apart by at most `merge_gap` (s); sorted
    by start, then agent."""
    s = run.steps
    t = s["t"]
    out = []
    for kind, key in (("inter-agent", "vf_inter"), ("obstacle", "vf_obstacle")):
        for i in range(s[key].shape[1]):
            a, b = _runs(s[key][:, i])
            if not a.size:
                continue
            stop = np.minimum(b + 1, len(t) - 1)  # an activation ends at the first sample it is off
            new = np.concatenate([[True], t[a[1:]] - t[stop[:-1]] > merge_gap + 1e-9])
            firsts, lasts = a[new], np.concatenate([stop[np.nonzero(new)[0][1:] - 1], stop[-1:]])
            out += [dict(agent=i, kind=kind, start=float(t[x]), end=float(t[y])) for x, y in zip(firsts, lasts)]
    out.sort(key=lambda e: (e["start"], e["agent"]))
    return out


def encounters(run):
    """Every close approach of two agents (docs/outputs.md `encounters`): it opens when their
    flown distance drops below `pair_range` and closes once they stayed at or beyond it for
    1 s (`end` = the last time within range; the closing sample is the one 1 s after the
    first sample out of range). `delay` is the growth of each plan's along-track lag from
    the opening sample to the closing one (the last sample if still open) over the
    reference speed at the opening. Sorted by start, then agents."""
    s, m = run.steps, run.su.metrics
    t, P = s["t"], s["P"]
    last = len(t) - 1
    lag, speed = along_lag(run)
    gap = int(round(1.0 / run.su.dt))
    out = []
    N = P.shape[1]
    for i in range(N):
        for j in range(i + 1, N):
            d = _norm(P[:, i] - P[:, j])
            starts, ends = _runs(d < m["pair_range"])
            if not starts.size:
                continue
            # a new encounter when the previous one closed: out of range through its closing sample
            new = np.concatenate([[True], starts[1:] > ends[:-1] + 1 + gap])
            firsts = starts[new]
            lasts = np.concatenate([ends[np.nonzero(new)[0][1:] - 1], ends[-1:]])
            for a, b in zip(firsts, lasts):
                k = a + int(np.argmin(d[a:b + 1]))
                close = b + 1 + gap
                still_open = close > last
                close = min(close, last)
                delay = [float((lag[close, q] - lag[a, q]) / speed[a, q]) if speed[a, q] > 0 else 0.0
                         for q in (i, j)]
                out.append(dict(agents=[i, j], start=float(t[a]), end=float(t[b]), t_closest=float(t[k]),
                                closest=float(d[k]), violation=bool(d[k] < m["safety_distance"]),
                                delay=delay, open_at_end=bool(still_open)))
    out.sort(key=lambda e: (e["start"], e["agents"]))
    return out


def summarise(run, eps, reading=READING):
    """Everything the tests compare with summary.json: `tracking`, `formation` (with a
    planner), `vf_activations`, `encounters`, and the settling bands for the error bounds
    `eps` (group -> eps: "position", "attitude", "attitude_raw")."""
    s, m = run.steps, run.su.metrics
    errors = dict(position=(s["P"] - s["xd"], m["position_tol"]), attitude=(s["A"] - s["xf"], m["attitude_tol"]),
                  attitude_raw=(s["A"] - s["Ad"], m["attitude_tol"]))
    out = dict(steps=len(s["t"]), t_end=float(s["t"][-1]), tracking=tracking(run, reading),
               bands={g: settling_band(e, s["t"], tol, eps[g]) for g, (e, tol) in errors.items()})
    if run.su.planner is not None:
        out.update(formation=formation(run, reading), vf_activations=vf_activations(run),
                   encounters=encounters(run))
    return out
