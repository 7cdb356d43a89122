"""Test-side helpers of the cross-check (not part of the independent implementation):
reading skyform's run folders and comparing them with a `Run` and its metrics.

Nothing here computes a model quantity; the numbers compared come from simulate.py and
metrics.py on one side and from skyform's timeseries.csv / summary.json on the other.
"""

from __future__ import annotations

import csv
import json
import math
import subprocess
from pathlib import Path

import numpy as np

from . import batch, metrics


def run_skyform(binary: Path, scenario: Path, out: Path, sets: dict, wait=True):
    """`skyform run scenario --out out --set k=v …` (exit 0, or 3 for a diverged run).
    With wait=False the process is returned running (call `finish` on it)."""
    assert binary.exists(), f"{binary} is missing: build it with `cargo build --release --bin skyform`"
    args = [str(binary), "run", str(scenario), "--out", str(out), "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    return finish(proc) if wait else proc


def finish(proc):
    _, err = proc.communicate()
    assert proc.returncode in (0, 3), err
    return proc.returncode


def read_timeseries(folder: Path) -> dict:
    """timeseries.csv of one run folder as arrays of shape (samples, agents)."""
    with open(folder / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], float)
    n_agents = int(data[:, 1].max()) + 1
    data = data[: data.shape[0] // n_agents * n_agents]
    return {h: data[:, i].reshape(-1, n_agents) for i, h in enumerate(head)}


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


# timeseries.csv column -> (record key, component)
COLUMNS = {
    "x": ("P", 0), "y": ("P", 1), "z": ("P", 2),
    "roll": ("A", 0), "pitch": ("A", 1), "yaw": ("A", 2),
    "roll_d": ("Ad", 0), "pitch_d": ("Ad", 1),
    "xd": ("xd", 0), "yd": ("xd", 1), "zd": ("xd", 2),
    "fz_hat": ("fz_hat", None), "thrust": ("T", None),
    "roll_f": ("xf", 0), "pitch_f": ("xf", 1),
}


def difference(csvd: dict, rec: dict, columns, t_max=None) -> dict:
    """max |skyform − independent| per column over the common samples (t ≤ t_max)."""
    n = min(csvd["t"].shape[0], rec["t"].shape[0])
    t = csvd["t"][:n, 0]
    assert np.allclose(t, rec["t"][:n], atol=1e-12)
    keep = t <= (t_max if t_max is not None else np.inf) + 1e-12
    out = {}
    for col in columns:
        key, j = COLUMNS[col]
        theirs = csvd[col][:n][keep]
        mine = rec[key][:n][keep] if j is None else rec[key][:n, :, j][keep]
        out[col] = float(np.max(np.abs(theirs - mine)))
    return out


def assert_within(diff: dict, tol: dict, case: str):
    bad = {c: (d, tol[c]) for c, d in diff.items() if not d <= tol[c]}
    print(f"{case}: " + ", ".join(f"{c} {d:.1e}" for c, d in diff.items()))
    assert not bad, f"{case}: skyform and the independent implementation differ: {bad}"


# -- summary.json ---------------------------------------------------------------------

class Tally:
    """Collects |skyform − independent| per metric name (worst over agents and axes) and
    the metrics outside their tolerance."""

    def __init__(self, case):
        self.case, self.worst, self.bad, self.count = case, {}, [], 0

    def num(self, name, theirs, mine, tol, rel=False):
        """Two numbers (None/nan: both must be null) within tol (× |theirs| if rel)."""
        self.count += 1
        t_null = theirs is None or (isinstance(theirs, float) and math.isnan(theirs))
        m_null = mine is None or bool(np.isnan(mine))
        if t_null or m_null:
            if t_null != m_null:
                self.bad.append((name, theirs, mine, "null on one side only"))
            return
        d = abs(float(theirs) - float(mine))
        bound = tol * abs(float(theirs)) if rel else tol
        self.worst[name] = max(self.worst.get(name, 0.0), d / abs(float(theirs)) if rel and theirs else d)
        if not d <= bound:
            self.bad.append((name, theirs, float(mine), f"|diff| {d:.3e} > {bound:.3e}"))

    def same(self, name, theirs, mine):
        self.count += 1
        if theirs != mine:
            self.bad.append((name, theirs, mine, "differ"))

    def settling(self, name, theirs, band):
        """skyform's settling time within the band the independent error allows (see
        metrics.settling_band)."""
        self.count += 1
        lo, hi, null_ok, null_needed = band
        ok = null_ok if theirs is None else (not null_needed and lo - 1e-9 <= theirs <= hi + 1e-9)
        if not ok:
            self.bad.append((name, theirs, band, "settling time outside the band"))

    def check(self):
        print(f"{self.case}: {self.count} numbers compared; worst |diff| per metric: "
              + ", ".join(f"{k} {v:.1e}" for k, v in sorted(self.worst.items())))
        assert not self.bad, f"{self.case}: summary.json differs from the independent metrics: {self.bad}"


_TRACKING_GROUPS = {"position": "pos", "attitude": "att", "attitude_raw": "att_raw"}


def compare_summary(summary: dict, mine: dict, tol: dict, case: str) -> Tally:
    """Every per-agent number of summary.json against `metrics.summarise`'s (tol: metrics
    kind -> tolerance, see test_independent.py)."""
    tally = Tally(case)
    tr, fm = mine["tracking"], mine.get("formation")
    tally.same("steps", summary["steps"], mine["steps"])
    tally.num("t_end", summary["t_end"], mine["t_end"], 1e-12)
    tally.num("bounds.position", summary["bounds"]["position"], tr["bounds"][0], 0.0)
    tally.num("bounds.attitude", summary["bounds"]["attitude"], tr["bounds"][1], 0.0)
    for i, agent in enumerate(summary["agents"]):
        for group, kind in _TRACKING_GROUPS.items():
            for k in range(3):
                theirs, g = agent[group][k], tr[group]
                tally.settling(f"{group}.settling_time", theirs["settling_time"], mine["bands"][group][i][k])
                for key in ("max_abs", "max_abs_after_bound", "rms"):
                    tally.num(f"{group}.{key}", theirs[key], g[key][i, k], tol[kind])
        tally.num("max_tilt_after_bound", agent["max_tilt_after_bound"], tr["max_tilt_after_bound"][i], tol["att"])
        for key in ("peak_thrust", "peak_thrust_after_1s"):
            tally.num(key, agent[key], tr[key][i], tol["thrust"])
        for k in range(3):
            tally.num("peak_tau", agent["peak_tau"][k], tr["peak_tau"][i, k], tol["tau_rel"], rel=True)
            tally.num("tau_variation_per_s", agent["tau_variation_per_s"][k], tr["tau_variation_per_s"][i, k],
                      tol["tau_rel"], rel=True)
        tally.num("peak_tau_after_bound", agent["peak_tau_after_bound"], tr["peak_tau_after_bound"][i],
                  tol["tau_rel"], rel=True)
        tally.num("steady_max_abs_ez", agent["steady_max_abs_ez"], tr["steady_max_abs_ez"][i], tol["pos"])
        tally.num("fz_estimate_rms_error", agent["fz_estimate_rms_error"], tr["fz_estimate_rms_error"][i], tol["fz"])
        tally.num("max_abs_weight", agent["max_abs_weight"], tr["max_abs_weight"][i], tol["fz"])
        for key in ("guarded_steps", "infeasible_steps"):
            tally.same(key, agent[key], int(tr[key][i]))
        if fm is not None:
            _compare_formation(tally, agent["formation"], fm, i, tol)
    if fm is not None:
        _compare_lists(tally, summary, mine, tol)
    return tally


def _compare_formation(tally, theirs, fm, i, tol):
    for key, kind in (("min_obstacle_center_distance", "pos"), ("min_obstacle_surface_distance", "pos"),
                      ("min_planned_surface_distance", "plan")):
        ours = fm.get(key, np.zeros((fm["final_plan_offset"].size, 0)))[i]
        tally.same(f"formation.{key} count", len(theirs[key]), len(ours))
        for a, b in zip(theirs[key], ours):
            tally.num(f"formation.{key}", a, b, tol[kind])
    tally.num("formation.min_agent_distance", theirs["min_agent_distance"],
              fm["min_agent_distance"][i] if "min_agent_distance" in fm else None, tol["pos"])
    tally.num("formation.max_planned_acceleration", theirs["max_planned_acceleration"],
              fm["max_planned_acceleration"][i], tol["plan_rel"], rel=True)
    for key in ("final_plan_offset", "max_plan_offset", "final_delay", "reference_length"):
        tally.num(f"formation.{key}", theirs[key], fm[key][i], tol["plan"])
    for key in ("longest_stall", "capture_duration"):
        tally.num(f"formation.{key}", theirs[key], fm[key][i], tol["time"])
    tally.num("formation.path_length", theirs["path_length"], fm["path_length"][i], tol["path"])
    for key in ("stuck", "captured"):
        tally.same(f"formation.{key}", theirs[key], bool(fm[key][i]))
    tally.same("formation.separation_violation", theirs["separation_violation"],
               bool(fm["separation_violation"][i]) if "separation_violation" in fm else False)
    tally.same("formation.vf_steps", theirs["vf_steps"], int(fm["vf_steps"][i]))


def _compare_lists(tally, summary, mine, tol):
    """vf_activations and encounters, item by item."""
    theirs, ours = summary["vf_activations"], mine["vf_activations"]
    tally.same("vf_activations count", len(theirs), len(ours))
    for a, b in zip(theirs, ours):
        tally.same("vf_activations agent/kind", (a["agent"], a["kind"]), (b["agent"], b["kind"]))
        for key in ("start", "end"):
            tally.num(f"vf_activations.{key}", a[key], b[key], tol["time"])
    theirs, ours = summary["encounters"], mine["encounters"]
    tally.same("encounters count", len(theirs), len(ours))
    for a, b in zip(theirs, ours):
        tally.same("encounters agents/violation/open_at_end", (a["agents"], a["violation"], a["open_at_end"]),
                   (b["agents"], b["violation"], b["open_at_end"]))
        for key in ("start", "end", "t_closest"):
            tally.num(f"encounters.{key}", a[key], b[key], tol["time"])
        tally.num("encounters.closest", a["closest"], b["closest"], tol["pos"])
        for x, y in zip(a["delay"], b["delay"]):
            tally.num("encounters.delay", x, y, tol["plan"])


def summary_bands(run, tol):
    """metrics.summarise with the settling bands for the position/attitude tolerances."""
    return metrics.summarise(run, eps={"position": tol["pos"], "attitude": tol["att"],
                                       "attitude_raw": tol["att_raw"]})


# -- the long runs, flown in worker processes ----------------------------------------

def fly(specs, sets, options, tol):
    """Fly the scenarios `specs` [(path, variant), …] with the overrides `sets` (as one
    batch when there are several: batch.py) and return, per scenario, its status, the
    timeseries samples and `summary_bands(run, tol)` — small, picklable results."""
    from . import load_scenario, simulate
    setups = [load_scenario(str(path), sets)[variant] for path, variant in specs]
    su = setups[0] if len(setups) == 1 else batch.combine(setups)
    run = simulate(su, **options)
    runs = [run] if len(setups) == 1 else batch.split(run, setups)
    out = []
    for r in runs:
        res = dict(status=r.status, sampled=r.sampled(), summary=summary_bands(r, tol))
        if r.su.planner is not None:  # the stall under the other readings of "barely moving"
            res["stall_readings"] = {
                k: metrics.formation(r, dict(metrics.READING, **{k: v}))["longest_stall"]
                for k, v in (("stall_speed", "norm"), ("stall_span", "span"))}
        out.append(res)
    return out
