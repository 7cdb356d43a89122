"""Cross-check of skyform against an independent numpy implementation (tests/python/independent).

Each test runs the release binary on a scenario, integrates the same scenario with the
independent implementation, and compares the trajectories from timeseries.csv. Every
tolerance is stated with its reason; docs/crosscheck.md lists the measured agreements
and what the two implementations share.
"""

from __future__ import annotations

import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from independent import load_scenario, simulate

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "skyform"
SCEN = ROOT / "scenarios"

# skyform's filter start and FTSMC guard, which differ from the spec's text (docs/crosscheck.md,
# findings 1 and 2); every comparison uses them, and `test_negative_controls` shows that the
# spec's versions are detected.
SKYFORM = dict(filter_start="attitude", ftsmc_guard_both=True)


def run_skyform(scenario: Path, out: Path, sets: dict, variant: str | None = None) -> dict:
    """Run `skyform run` and read timeseries.csv into arrays of shape (samples, agents)."""
    assert BIN.exists(), f"{BIN} is missing: build it with `cargo build --release --bin skyform`"
    args = [str(BIN), "run", str(scenario), "--out", str(out)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode in (0, 3), proc.stderr
    path = out / variant / "timeseries.csv" if variant else out / "timeseries.csv"
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], float)
    n_agents = int(data[:, 1].max()) + 1
    data = data[: data.shape[0] // n_agents * n_agents]
    return {h: data[:, i].reshape(-1, n_agents) for i, h in enumerate(head)}


def ours(scenario: Path, sets: dict, variant: str = "default", **options):
    overrides = {k: _toml_value(v) for k, v in sets.items()}
    su = load_scenario(str(scenario), overrides)[variant]
    rec, status = simulate(su, **{**SKYFORM, **options})
    return rec, status


def _toml_value(v):
    if isinstance(v, str):
        import tomllib

        return tomllib.loads(f"v = {v}")["v"]
    return v


# timeseries.csv column -> (record key, component)
COLUMNS = {
    "x": ("P", 0), "y": ("P", 1), "z": ("P", 2),
    "roll": ("A", 0), "pitch": ("A", 1), "yaw": ("A", 2),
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


# Tolerances for cases that are not chaotic. Both sides integrate the same ODE with the
# same dt, control hold and RK4 in float64, so they differ only by rounding (operation
# order, libm): measured ≤ 1e-15 m / 4e-14 rad over 6 s of §4.1 (docs/crosscheck.md).
# 1e-9 leaves six orders of magnitude for rounding growth and is still ~10⁷ below the
# smallest modelling difference tried in `test_negative_controls`.
TIGHT_M = 1e-9
TIGHT_RAD = 1e-9


def test_41_ptsmc_paper_plant(tmp_path):
    """§4.1 PTSMC on the paper plant, 3 s (covers the large initial transient, the guard
    and the start of the limit cycle), with a non-zero initial attitude so that the
    command filter's start and the attitude loop are exercised from t = 0."""
    scen = SCEN / "paper-4.1-ptsmc.toml"
    sets = {"simulation.duration": 3.0, "simulation.output_every": 5,
            "initial.attitude_deg": "[5.0, -3.0, 10.0]"}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    mine, status = ours(scen, sets)
    assert status[0] == "completed"
    cols = ["x", "y", "z", "roll", "pitch", "yaw", "roll_f", "pitch_f", "thrust"]
    tol = {c: TIGHT_M for c in cols} | {"thrust": 1e-9 * 100}  # N: thrust ≈ 10–80 N, same relative bound
    assert_within(difference(theirs, mine, cols), tol, "§4.1 PTSMC")


def test_negative_controls(tmp_path):
    """The comparison can fail: small changes of the kind a misreading would make, applied
    to the independent side only, exceed the tolerances above by orders of magnitude."""
    scen = SCEN / "paper-4.1-ptsmc.toml"
    sets = {"simulation.duration": 1.0, "simulation.output_every": 5}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    cols = ["x", "y", "z", "roll", "pitch"]
    # the spec's filter start x_f(0) = A_d(0) instead of skyform's x_f(0) = A(0)
    mine, _ = ours(scen, sets, filter_start="desired")
    d = difference(theirs, mine, cols)
    print("filter start A_d(0):", d)
    assert max(d.values()) > 1e3 * TIGHT_M
    # ε_N 1 % larger
    mine, _ = ours(scen, {**sets, "controller.position.epsilon_n": 0.202})
    d = difference(theirs, mine, cols)
    print("epsilon_n × 1.01:", d)
    assert max(d.values()) > 1e3 * TIGHT_M
