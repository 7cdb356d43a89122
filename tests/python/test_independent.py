"""Cross-check of skyform against an independent numpy implementation (tests/python/independent).

Each test runs the release binary on a scenario, integrates the same scenario with the
independent implementation, and compares the trajectories from timeseries.csv. Every
tolerance is stated with its reason; docs/crosscheck.md lists the measured agreements
and what the two implementations share.
"""

from __future__ import annotations

import csv
import json
import subprocess
try:
    import tomllib  # Python ≥ 3.11
except ModuleNotFoundError:  # pragma: no cover - older Pythons: the same parser from PyPI
    import tomli as tomllib
from pathlib import Path

import numpy as np

from independent import load_scenario, simulate
from independent.laws import Rbf

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "skyform"
SCEN = ROOT / "scenarios"

# How skyform resolves what the spec and docs leave open, found by comparison (docs/crosscheck.md,
# "Findings"). Every comparison uses them; `test_negative_controls` shows that the spec's
# versions are detected where they differ.
SKYFORM = dict(ftsmc_guard_both=True, rotor_start="hover",
               stage_normalise=True, spin=(1, -1, 1, -1), planner_held=("s_a", "vf_a", "on_o"),
               parallel_tol=1e-3)


def run_skyform(scenario: Path, out: Path, sets: dict, variant: str | None = None) -> dict:
    """Run `skyform run` and read timeseries.csv into arrays of shape (samples, agents)."""
    assert BIN.exists(), f"{BIN} is missing: build it with `cargo build --release --bin skyform`"
    args = [str(BIN), "run", str(scenario), "--out", str(out)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode in (0, 3), proc.stderr
    return run_skyform_output(out / variant if variant else out)


def run_skyform_output(folder: Path) -> dict:
    """timeseries.csv of one run folder as arrays of shape (samples, agents)."""
    with open(folder / "timeseries.csv", newline="") as f:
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
    """A `--set` value as skyform reads it: strings are TOML."""
    return tomllib.loads(f"v = {v}")["v"] if isinstance(v, str) else v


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
# order, libm): measured ≤ 1e-12 m / rad in every case below (docs/crosscheck.md).
# 1e-9 leaves three orders of magnitude for rounding growth and is still ≥ 10⁴ below the
# modelling differences tried in the negative controls (5e-5 m for ε_N 1 % larger); it even
# resolves an integration detail (the rigid body's thrust direction from the unnormalised
# stage quaternion: 7.5e-9 rad in 2 s).
TIGHT_M = 1e-9  # m, and m/s² for f̂_z
TIGHT_RAD = 1e-9
TIGHT_N = 1e-7  # thrust is 10–400 N here: the same ≈1e-9 relative bound


def tight(cols):
    angles = {"roll", "pitch", "yaw", "roll_f", "pitch_f"}
    return {c: TIGHT_RAD if c in angles else TIGHT_N if c == "thrust" else TIGHT_M for c in cols}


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
    assert_within(difference(theirs, mine, cols), tight(cols), "§4.1 PTSMC")


def test_41_ptsmc_spec_filter_start(tmp_path):
    """§4.1 PTSMC with the command filter started as the spec says, x_f(0) = A_d(0)
    (`controller.filter.start = "command"`; skyform's default starts at A(0), errata 17).
    Same tolerances and reasons as above."""
    scen = SCEN / "paper-4.1-ptsmc.toml"
    sets = {"simulation.duration": 3.0, "simulation.output_every": 5,
            "controller.filter.start": '"command"'}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    mine, status = ours(scen, sets)
    assert status[0] == "completed"
    cols = ["x", "y", "z", "roll", "pitch", "roll_f", "pitch_f", "thrust"]
    assert_within(difference(theirs, mine, cols), tight(cols), "§4.1 PTSMC, filter start A_d(0)")


def test_negative_controls(tmp_path):
    """The comparison can fail: small changes of the kind a misreading would make, applied
    to the independent side only, exceed the tolerances above by orders of magnitude."""
    scen = SCEN / "paper-4.1-ptsmc.toml"
    sets = {"simulation.duration": 1.0, "simulation.output_every": 5}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    cols = ["x", "y", "z", "roll", "pitch"]
    # the spec's filter start x_f(0) = A_d(0) instead of skyform's default x_f(0) = A(0)
    mine, _ = ours(scen, sets, filter_start="command")
    d = difference(theirs, mine, cols)
    print("filter start A_d(0):", d)
    assert max(d.values()) > 1e3 * TIGHT_M
    # ε_N 1 % larger
    mine, _ = ours(scen, {**sets, "controller.position.epsilon_n": 0.202})
    d = difference(theirs, mine, cols)
    print("epsilon_n × 1.01:", d)
    assert max(d.values()) > 1e3 * TIGHT_M
    # the RBF leakage α₂υ doubled (2υ, errata 5 / issue 11's mutation)
    scen = SCEN / "paper-4.2.toml"
    theirs = run_skyform(scen, tmp_path / "rbf", sets, "rbf-ptsmc")
    su = load_scenario(str(scen))["rbf-ptsmc"]
    leak = Rbf(su.rbf, su.position).leak
    mine, _ = ours(scen, {**sets, "rbf-ptsmc:controller.estimator.leakage": 2 * leak}, "rbf-ptsmc")
    d = difference(theirs, mine, ["fz_hat", "z"])
    print("leakage × 2:", d)
    assert d["fz_hat"] > 1e3 * TIGHT_M


def test_negative_control_planner(tmp_path):
    """Our first reading of the planner step, the whole of Γ evaluated at every RK4 stage,
    differs from skyform's (inter-agent part and triggers held over the step) by far more
    than the tolerance: the comparison resolves how Γ is integrated."""
    scen = tmp_path / "scenario.toml"
    scen.write_text(APPROACH)
    sets = {"simulation.duration": 1.0}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    mine, _ = ours(scen, sets, planner_held=())
    d = difference(theirs, mine, ["xd", "yd", "zd"])
    print("Γ at every stage:", d)
    assert max(d.values()) > 1e3 * TIGHT_M


def settling(e: np.ndarray, t: np.ndarray, tol: float = 0.01) -> float:
    """Last sample time with |e| > tol (0 if never), as docs/outputs.md defines it."""
    above = np.nonzero(np.abs(e) > tol)[0]
    return float(t[above[-1]]) if above.size else 0.0


def test_41_ftsmc_paper_plant(tmp_path):
    """§4.1 FTSMC baseline on the paper plant, 3 s, every step recorded.

    The FTSMC loop is sensitive: |e|^{a−1} (a = 0.5) and sig(s)^p (p = 0.5) have unbounded
    slopes at 0, and each time an error component crosses zero a rounding-level difference
    is amplified (measured: a 1e-15 m change of the initial position grows to 1e-5 rad by
    0.2 s and 5e-2 rad by 3 s in the independent implementation alone). So: (1) until
    0.1 s, before the first such crossing, the tight tolerance; (2) over the whole run,
    |skyform − independent| within 5× the spread that 1e-15 m initial perturbations cause
    in the independent implementation itself (measured ratio ≤ 1.2); (3) the settling
    times of the three position axes equal to within 2 ms (measured: identical)."""
    scen = SCEN / "paper-4.1-ftsmc.toml"
    sets = {"simulation.duration": 3.0, "simulation.output_every": 1}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    mine, status = ours(scen, sets)
    assert status[0] == "completed"
    cols = ["x", "y", "z", "roll", "pitch", "thrust"]
    assert_within(difference(theirs, mine, cols, t_max=0.1), tight(cols), "§4.1 FTSMC, t ≤ 0.1 s")
    spread = {c: 0.0 for c in cols}
    for p in ("[1e-15, 0.0, 0.0]", "[0.0, -1e-15, 0.0]"):
        pert, _ = ours(scen, {**sets, "initial.position": p})
        for c, key_j in COLUMNS.items():
            if c in cols:
                key, j = key_j
                a = pert[key] if j is None else pert[key][:, :, j]
                b = mine[key] if j is None else mine[key][:, :, j]
                spread[c] = max(spread[c], float(np.max(np.abs(a - b))))
    d = difference(theirs, mine, cols)
    print("§4.1 FTSMC, 3 s: spread of 1e-15 m perturbations:", {c: f"{v:.1e}" for c, v in spread.items()})
    assert_within(d, {c: 5 * spread[c] for c in cols}, "§4.1 FTSMC, 3 s")
    t = theirs["t"][:, 0]
    for axis, col in enumerate(("ex", "ey", "ez")):
        a = settling(theirs[col][:, 0], t)
        b = settling(mine["E"][:, 0, axis], mine["t"])
        print(f"settling {col}: skyform {a:.3f} s, independent {b:.3f} s")
        assert abs(a - b) <= 0.002


def test_42_ptsmc_and_rbf_ptsmc(tmp_path):
    """§4.2: PTSMC and RBF-PTSMC under f_z = 1 + 0.5 sin t, 3 s (the estimate's fast rise
    and the start of its slow drift). Tight tolerances: the RBF weights are part of the
    RK4 state and nothing here is sensitive (measured ≤ 3e-16 m, 2e-15 m/s² in f̂_z)."""
    scen = SCEN / "paper-4.2.toml"
    sets = {"simulation.duration": 3.0, "simulation.output_every": 5}
    cols = ["x", "y", "z", "roll", "pitch", "fz_hat"]
    run_skyform(scen, tmp_path / "run", sets, "ptsmc")  # writes both variants
    for variant in ("ptsmc", "rbf-ptsmc"):
        theirs = run_skyform_output(tmp_path / "run" / variant)
        mine, status = ours(scen, sets, variant)
        assert status[0] == "completed"
        if variant == "rbf-ptsmc":
            assert np.max(np.abs(mine["fz_hat"])) > 0.3  # the estimate is really exercised
        assert_within(difference(theirs, mine, cols), tight(cols), f"§4.2 {variant}")


# Small APF cases (beyond the shipped files, which take 200 s): three agents closer than
# R_ς = 5 m to each other, so the inter-agent repulsion acts from t = 0, and one obstacle
# whose repulsion shell they reach. The vehicles (PTSMC, paper plant) fly the plans.
APPROACH = """
name = "xcheck-approach"
[simulation]
dt = 0.001
duration = 4.0
output_every = 5
[reference]
kind = "line"
start = [0.0, 0.0, 0.0]
velocity = [0.0, 1.0, 0.0]
[formation]
offsets = [[3.0, 0.0, 0.0], [-3.0, 0.0, 0.0]]
[initial]
from_reference = true
[planner]
[planner.virtual_force]
rule = "head-on"
[[obstacles]]
center = [0.0, 8.0, 0.0]
radius = 2.5
"""

# Hover reference, agents packed 1.9–3.6 m apart and within the obstacle's shell: they are
# pushed apart *along* the repulsion, which is what the paper's trigger reacts to.
BOUNCE = """
name = "xcheck-bounce"
[simulation]
dt = 0.001
duration = 3.0
output_every = 5
[reference]
kind = "hover"
position = [0.0, 0.0, 0.0]
[formation]
offsets = [[2.0, 0.5, 0.3], [-1.5, 1.0, -0.4]]
[initial]
from_reference = true
[planner]
[planner.virtual_force]
rule = "paper"
[[obstacles]]
center = [0.5, -6.0, 0.2]
radius = 3.0
"""

APF_COLS = ["x", "y", "z", "roll", "pitch", "xd", "yd", "zd"]


def _apf_case(tmp_path, text, sets, case, min_vf_steps):
    scen = tmp_path / "scenario.toml"
    scen.write_text(text)
    theirs = run_skyform(scen, tmp_path / "run", sets)
    mine, status = ours(scen, sets)
    assert status[0] == "completed"
    assert_within(difference(theirs, mine, APF_COLS), tight(APF_COLS), case)
    n = min(theirs["t"].shape[0], mine["t"].shape[0])
    for col in ("vf_inter", "vf_obstacle"):
        flags = theirs[col][:n].astype(bool)
        assert np.array_equal(flags, mine[col][:n]), f"{case}: {col} differs"
        print(f"{case}: {col} active in {int(flags.sum())} agent-samples (identical)")
        assert flags.sum() >= min_vf_steps[col], f"{case}: {col} not exercised"
    # the inter-agent repulsion is active: some pair is closer than R_ς = 5 m
    xd = mine["xd"]
    gaps = np.linalg.norm(xd[:, :, None, :] - xd[:, None, :, :], axis=-1)
    gaps[:, np.arange(xd.shape[1]), np.arange(xd.shape[1])] = np.inf
    assert gaps.min() < 5.0
    return mine


# Tight tolerances for the planner too: measured 0 m in ξ_d and ≤ 2e-14 m in P over 3–4 s.
# The triggers are discrete, so a misreading of any of them (or of the held/stage split of
# Γ, see docs/crosscheck.md) shows up at ≥ 1e-11 m within a few steps.


def test_apf_head_on_rule(tmp_path):
    _apf_case(tmp_path, APPROACH, {}, "APF head-on", {"vf_inter": 50, "vf_obstacle": 50})


def test_apf_detour_rule(tmp_path):
    sets = {"planner.virtual_force.rule": '"detour"', "planner.attraction_limit": 0.3}
    mine = _apf_case(tmp_path, APPROACH, sets, "APF detour + attraction limit",
                     {"vf_inter": 50, "vf_obstacle": 50})
    # the attraction limit is engaged: some plan is farther than 0.3 m from its reference
    assert np.max(np.linalg.norm(mine["xr"] - mine["xd"], axis=-1)) > 0.3


def test_apf_paper_rule(tmp_path):
    _apf_case(tmp_path, BOUNCE, {}, "APF paper", {"vf_inter": 50, "vf_obstacle": 10})


def test_43_shipped_scenario_start(tmp_path):
    """The shipped §4.3 file for its first 2 s: three agents 60 m apart (no interaction
    yet), RBF-PTSMC with the disturbance, the planner tracking the line reference. Every
    agent starts exactly on its plan (E = 0), so the zero-error branches of Ψ and the
    ε_sing guard of Ψ̇ are taken on the first step. Tight tolerances (measured ≤ 8e-15)."""
    scen = SCEN / "paper-4.3.toml"
    sets = {"simulation.duration": 2.0, "simulation.output_every": 5}
    theirs = run_skyform(scen, tmp_path / "run", sets)
    mine, status = ours(scen, sets)
    assert status[0] == "completed"
    cols = ["x", "y", "z", "roll", "pitch", "xd", "yd", "zd", "fz_hat"]
    assert_within(difference(theirs, mine, cols), tight(cols), "§4.3 shipped, 2 s")


def _diverges_alike(tmp_path, scen, sets, cols, case):
    """Both sides diverge at the same step and agree on the trajectory up to it (tight
    tolerances)."""
    theirs = run_skyform(scen, tmp_path / "run", sets)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    mine, status = ours(scen, sets)
    print(f"{case}: diverged at {summary['divergence']['t']} s ({summary['divergence']['quantity']}),"
          f" independent {status}")
    assert summary["status"] == "diverged" and status[0] == "diverged"
    assert abs(status[1] - summary["divergence"]["t"]) < 1e-9
    assert_within(difference(theirs, mine, cols), tight(cols), case)
    return theirs, mine


def test_41_faithful_diverges(tmp_path):
    """§4.1 as the paper writes it (no u_z floor): the command becomes infeasible (u_z ≤ 0),
    atan2 commands an inverted attitude and the tilt passes 90° (README: 0.073 s)."""
    scen = SCEN / "paper-4.1-ptsmc-faithful.toml"
    sets = {"simulation.duration": 0.2, "simulation.output_every": 1}
    theirs, mine = _diverges_alike(tmp_path, scen, sets, ["x", "y", "z", "roll", "pitch", "thrust"],
                                   "§4.1 faithful")
    n = min(theirs["t"].shape[0], mine["t"].shape[0])
    assert np.array_equal(theirs["infeasible"][:n].astype(bool), mine["infeasible"][:n])
    assert mine["infeasible"].sum() > 10


# A plan inside an obstacle's sphere (the follower) and one 0.05 m outside it (the leader):
# the obstacle push uses X = max(distance to the sphere, min_distance) = 0.1 m and points
# outward (spec §3 [choice], docs/scenarios.md `min_distance`), ≈ 4.9e4 m/s². No vehicle
# follows that; the run ends on the speed limit.
INSIDE = """
name = "xcheck-inside"
[simulation]
dt = 0.001
duration = 0.3
output_every = 1
[reference]
kind = "hover"
position = [0.0, 0.0, 0.0]
[formation]
offsets = [[0.5, 1.0, 0.0]]
[initial]
from_reference = true
[planner]
[planner.virtual_force]
rule = "head-on"
[[obstacles]]
center = [0.0, 2.05, 0.0]
radius = 2.0
"""


def test_apf_inside_obstacle_sphere(tmp_path):
    scen = tmp_path / "scenario.toml"
    scen.write_text(INSIDE)
    _diverges_alike(tmp_path, scen, {}, APF_COLS, "APF inside a sphere")


def test_rigid_body(tmp_path):
    """The rigid body (beyond the paper), §4.1 PTSMC: ideal rotors and 5 ms motor lag for
    2 s, 20 ms lag until it diverges, rotor limits 0…8 N for 2 s. Tight tolerances
    (measured ≤ 5e-15 m, 9e-14 rad) and the same divergence time to the step."""
    scen = SCEN / "rigid-4.1.toml"
    sets = {"simulation.duration": 2.0, "simulation.output_every": 5}
    cols = ["x", "y", "z", "roll", "pitch", "yaw", "thrust"]
    cases = [("rigid-ideal", {}), ("rigid-ideal", {"vehicle.rotors.time_constant": 0.005}),
             ("rigid-lag", {}), ("rigid-limits", {})]
    for k, (variant, extra) in enumerate(cases):
        run_sets = {**sets, **{f"{variant}:{p}": v for p, v in extra.items()}}
        theirs = run_skyform(scen, tmp_path / f"run{k}", run_sets, variant)
        mine, status = ours(scen, run_sets, variant)
        summary = json.loads((tmp_path / f"run{k}" / variant / "summary.json").read_text())
        name = f"rigid {variant} {extra or ''}"
        if summary["status"] == "diverged":
            print(f"{name}: diverged at {summary['divergence']['t']} s (skyform), {status[1]} s (independent)")
            assert status[0] == "diverged" and abs(status[1] - summary["divergence"]["t"]) < 1e-9
        else:
            assert status[0] == "completed"
        assert_within(difference(theirs, mine, cols), tight(cols), name)
        if variant == "rigid-limits":
            # negative control: the opposite yaw-reaction sign is detected once rotors clamp
            flipped, _ = ours(scen, run_sets, variant, spin=(-1, 1, -1, 1))
            d = difference(theirs, flipped, ["x", "y", "z"])
            print("rigid-limits with the opposite rotor spin:", d)
            assert max(d.values()) > 1e3 * TIGHT_M
