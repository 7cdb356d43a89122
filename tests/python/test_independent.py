"""Cross-check of skyform against an independent numpy implementation (tests/python/independent).

Each test runs the release binary on a scenario, integrates the same scenario with the
independent implementation, and compares the trajectories of timeseries.csv and — for the
full-length §4.1, §4.2, §4.3 and keep-right encounter runs — every per-agent number of
summary.json with the independent side's own metrics (independent/metrics.py, computed
from its own every-step arrays). Every tolerance is stated with its reason;
docs/crosscheck.md lists the measured agreements and what the two implementations share.

The long numpy runs (§4.3: 200 s, 200 001 steps) are flown in two worker processes started
with the module (fixture `flights`), so they overlap with the short tests.
"""

from __future__ import annotations

import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
try:
    import tomllib  # Python ≥ 3.11
except ModuleNotFoundError:  # pragma: no cover - older Pythons: the same parser from PyPI
    import tomli as tomllib
from pathlib import Path

import numpy as np
import pytest

from independent import load_scenario, simulate
from independent.compare import (COLUMNS, assert_within, compare_summary, difference, finish,
                                 read_json, read_timeseries, run_skyform as _run)
from independent.laws import Rbf

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "skyform"
SCEN = ROOT / "scenarios"

# Options of the independent side that were FITTED: the docs it was written from were
# silent, and each value was found by switching the option until the difference to skyform
# fell to rounding (docs/crosscheck.md, "Fitted", which says how far each other value is
# from skyform; `test_negative_control_planner` and `test_rigid_body` test two of them).
# Every comparison uses them; the comparisons cannot detect an error in these choices.
SKYFORM = dict(ftsmc_guard_both=True, rotor_start="hover",
               stage_normalise=True, spin=(1, -1, 1, -1), planner_held=("s_a", "on_a", "on_o"),
               parallel_tol=1e-3)


def run_skyform(scenario: Path, out: Path, sets: dict, variant: str | None = None) -> dict:
    """Run `skyform run` and read timeseries.csv into arrays of shape (samples, agents)."""
    _run(BIN, scenario, out, sets)
    return read_timeseries(out / variant if variant else out)


run_skyform_output = read_timeseries


def ours(scenario: Path, sets: dict, variant: str = "default", **options):
    overrides = {k: _toml_value(v) for k, v in sets.items()}
    su = load_scenario(str(scenario), overrides)[variant]
    run = simulate(su, **{**SKYFORM, **options})
    return run.sampled(), run.status


def _toml_value(v):
    """A `--set` value as skyform reads it: strings are TOML."""
    return tomllib.loads(f"v = {v}")["v"] if isinstance(v, str) else v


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


def test_41_ptsmc_filter_start_command(tmp_path):
    """§4.1 PTSMC with the command filter started at the first command, x_f(0) = A_d(0)
    (`controller.filter.start = "command"`, docs/model.md §5.3; the default starts at A(0),
    errata 17).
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
    # the filter started at x_f(0) = A_d(0) instead of the default x_f(0) = A(0)
    mine, _ = ours(scen, sets, filter_start="command")
    d = difference(theirs, mine, cols)
    print("filter start A_d(0):", d)
    assert max(d.values()) > 1e3 * TIGHT_M
    # ε_N 1 % larger
    mine, _ = ours(scen, {**sets, "controller.position.epsilon_n": 0.202})
    d = difference(theirs, mine, cols)
    print("epsilon_n × 1.01:", d)
    assert max(d.values()) > 1e3 * TIGHT_M
    # the RBF leakage α₂υ doubled (2υ, errata 5)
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


# Eight agents: skyform steps them as one block of eight SIMD lanes of its batched kernel
# (`simulation.kernel = "batched"`, the default, for blocks of eight agents; fewer run its
# scalar per-agent code, docs/scenarios.md), so this case holds the lane code — the pair
# push of sim/batched/neighbours.rs, the sliding variable of `PredefinedTime::sliding` —
# against the independent side; every case above, three agents or fewer, runs the scalar
# code. A ring of radius 2 m: every pair closer than R_ς = 5 m, pushed apart from t = 0.
LANES8 = """
name = "xcheck-lanes"
[simulation]
dt = 0.001
duration = 2.0
output_every = 5
[reference]
kind = "hover"
position = [0.0, 0.0, 0.0]
[formation]
offsets = [[2.0, 0.0, 0.3], [1.4, 1.4, -0.3], [0.0, 2.0, 0.2], [-1.4, 1.4, -0.2],
           [-2.0, 0.0, 0.1], [-1.4, -1.4, -0.1], [0.0, -2.1, 0.25]]
[initial]
from_reference = true
[planner]
[planner.virtual_force]
rule = "paper"
"""


def test_apf_eight_agents_on_the_lanes(tmp_path):
    """The same comparison and tolerances as the APF cases above, on eight agents."""
    mine = _apf_case(tmp_path, LANES8, {}, "APF paper, eight agents (batched lanes)",
                     {"vf_inter": 50, "vf_obstacle": 0})
    assert mine["xd"].shape[1] == 8
    # the plans moved: the pair pushes acted (each plan leaves its hover point by > 1 cm)
    moved = np.linalg.norm(mine["xd"][-1] - mine["xr"][-1], axis=-1)
    print(f"eight agents: plans pushed {moved.min():.3f}–{moved.max():.3f} m off their references")
    assert moved.min() > 0.01


def _diverges_alike(tmp_path, scen, sets, cols, case, skyform_only=None):
    """Both sides diverge at the same step and agree on the trajectory up to it (tight
    tolerances). `skyform_only` are settings the independent side has no key for (its
    reader refuses keys it does not understand)."""
    theirs = run_skyform(scen, tmp_path / "run", {**sets, **(skyform_only or {})})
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
# outward (docs/model.md §3.5 [choice], docs/scenarios.md `min_distance`), ≈ 4.9e4 m/s². No vehicle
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
[collisions]
enabled = false
"""


def test_apf_inside_obstacle_sphere(tmp_path):
    scen = tmp_path / "scenario.toml"
    scen.write_text(INSIDE)
    # a start inside a sphere is refused at load time unless allowed: this case is that
    # start on purpose (the planner's behaviour there is what both sides compare)
    _diverges_alike(tmp_path, scen, {}, APF_COLS, "APF inside a sphere",
                    skyform_only={"checks.allow_start_inside": "true"})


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


# -- Full-length runs and summary.json ---------------------------------------------------
#
# Tolerances for the metrics (independent/compare.py `compare_summary`), by kind:
# - pos, att, att_raw, fz, plan: every such metric (max, max after the bound, RMS, steady
#   max, min distances, plan offsets, f̂_z error, max |Ŵ|, delays) moves by at most as much
#   as the samples it is computed from (1-Lipschitz in the sup norm), so it gets the
#   trajectory tolerance of its quantity;
# - settling times: skyform's must lie in the band the independent error allows when every
#   sample moves by the pos/att tolerance (metrics.settling_band); with the tolerances
#   below and these runs the band is one sample wide, so one sample off fails;
# - time (stall and capture lengths, activation and encounter times): the same sample;
#   skyform adds dt step by step (49.323 s comes out 2.4e-11 s short), 1e-9 s ≪ dt;
# - counts (guarded, infeasible, vf_steps) and flags: equal;
# - tau_rel: τ is not a compared trajectory column; the attitude law multiplies state
#   differences by its gains (≈ 1e3–1e4), measured ≤ 3e-13 relative, 1e-8 leaves 3e4×;
# - path: Σ‖ΔP‖ differs by at most the total variation of the position difference,
#   measured ≤ 5.5e-10 m; 1e-6 m;
# - plan_rel: max ‖Γ‖ from plans that agree to ≤ 1e-15 m.
TIGHT_METRICS = dict(pos=TIGHT_M, att=TIGHT_RAD, att_raw=TIGHT_RAD, fz=TIGHT_M, plan=TIGHT_M,
                     thrust=TIGHT_N, tau_rel=1e-8, time=1e-9, path=1e-6, plan_rel=1e-9)

# §4.3 is not chaotic but it is sensitive while the head-on virtual force releases the
# stalled plans (t ≈ 55–65 s, ‖Γ‖ up to 73 m/s²): there the closed loop amplifies a
# rounding-level change by ≈ 1e8 and then contracts again. Measured in the independent
# implementation alone, a 1-ulp change of the constant disturbance (1 → 1 + 2⁻⁵²) or of the
# mass moves P by 1.7e-8 m, A by 1.3e-6 rad, A_d by 3.0e-6 rad, f̂_z by 7.7e-8 m/s², T by
# 3.0e-5 N (the plans do not move: they do not depend on the vehicles), and the metrics by
# at most: 2.1e-11 m (position), 1.3e-9 rad (attitude_raw), 2.3e-9 N (peak thrust), 1.9e-8
# relative (τ variation), 3.2e-8 m (path length). The trajectory tolerances are 6–10× the
# trajectory spread, and bound the metrics as above; `tau_rel` and `path` are 30–50× the
# metric spread. skyform − independent is 4.8e-10 m, 2.8e-8 rad, 1.1e-9 m/s², 9.7e-8 N
# (docs/crosscheck.md).
SPREAD_43 = dict(pos=1e-7, att=1e-5, att_raw=3e-5, fz=5e-7, plan=TIGHT_M, thrust=3e-4,
                 tau_rel=1e-6, time=1e-9, path=1e-6, plan_rel=1e-9)

# The keep-right encounters, shortened to 45 s on both sides (every encounter, activation
# and obstacle slide of these cases is over by 40 s), flown as one batch of four worlds.
ENCOUNTERS = [("encounter-swap-2.toml", "default"), ("encounter-circle.toml", "n4"),
              ("encounter-offset.toml", "lateral-0.5"), ("encounter-obstacles.toml", "n2")]
ENCOUNTER_SETS = {"simulation.duration": 45.0}

JOBS = {  # test name -> arguments of compare.fly, flown in the worker processes in this order:
    # §4.3 (≈ 115 CPU-s) on one worker, the rest (≈ 50 CPU-s) on the other
    "test_43_full_run_and_metrics": ([(SCEN / "paper-4.3.toml", "default")], {}, SKYFORM, SPREAD_43),
    "test_41_full_run_and_metrics": ([(SCEN / "paper-4.1-ptsmc.toml", "default")], {}, SKYFORM, TIGHT_METRICS),
    "test_42_full_runs_metrics_and_rbf_ratio": ([(SCEN / "paper-4.2.toml", "ptsmc")], {}, SKYFORM, TIGHT_METRICS),
    "test_42_full_runs_metrics_and_rbf_ratio/rbf": ([(SCEN / "paper-4.2.toml", "rbf-ptsmc")], {}, SKYFORM,
                                                    TIGHT_METRICS),
    "test_keep_right_encounters": ([(SCEN / f, v) for f, v in ENCOUNTERS], ENCOUNTER_SETS, SKYFORM,
                                   TIGHT_METRICS),
}


@pytest.fixture(scope="module", autouse=True)
def flights(request):
    """The JOBS of the selected tests, submitted to two worker processes when the module
    starts (longest first); a test takes its results with `flights[name].result()`."""
    from independent.compare import fly
    selected = {item.name for item in request.session.items}
    wanted = [name for name in JOBS if name.split("/")[0] in selected]
    if not wanted:
        yield {}
        return
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    pool = ProcessPoolExecutor(max_workers=2, mp_context=ctx)
    futures = {name: pool.submit(fly, *JOBS[name]) for name in wanted}
    try:
        yield futures
    finally:  # after a failure (-x) or Ctrl-C, do not wait for the runs nobody will read
        unfinished = not all(f.done() for f in futures.values())
        pool.shutdown(wait=not unfinished, cancel_futures=True)
        if unfinished:
            for proc in list(getattr(pool, "_processes", {}).values()):  # the workers this pool started
                proc.terminate()


def _summary_case(flown, folder, tol, case):
    """summary.json of `folder` against the independent metrics; returns the Tally."""
    summary = read_json(folder / "summary.json")
    assert summary["status"] == "completed" and flown["status"][0] == "completed", case
    tally = compare_summary(summary, flown["summary"], tol, case)
    tally.check()
    return summary, tally


def test_41_full_run_and_metrics(tmp_path, flights):
    """§4.1 PTSMC, the shipped file, its full 20 s: the trajectories (every 10th step) to the
    tight tolerances, and every per-agent number of summary.json (settling times of the
    three axes, max |e| before and after the bound, RMS, attitude against x_f and A_d, peak
    thrust and τ, τ variation, steady max |e_z|, guarded and infeasible steps)."""
    scen = SCEN / "paper-4.1-ptsmc.toml"
    _run(BIN, scen, tmp_path / "run", {})
    (flown,) = flights["test_41_full_run_and_metrics"].result()
    cols = ["x", "y", "z", "roll", "pitch", "yaw", "roll_f", "pitch_f", "thrust"]
    assert_within(difference(read_timeseries(tmp_path / "run"), flown["sampled"], cols), tight(cols),
                  "§4.1 PTSMC, 20 s")
    summary, _ = _summary_case(flown, tmp_path / "run", TIGHT_METRICS, "§4.1 PTSMC, 20 s")
    pos = [summary["agents"][0]["position"][k]["settling_time"] for k in range(3)]
    print("§4.1 position settling (skyform):", pos)
    assert max(pos) > 1.0 and summary["agents"][0]["guarded_steps"] > 100  # the transient and the guard are exercised


def test_42_full_runs_metrics_and_rbf_ratio(tmp_path, flights):
    """§4.2, both variants for their full 20 s: trajectories, every per-agent number of
    summary.json (with f̂_z's RMS error and max |Ŵ|), and the RBF ratio of comparison.json
    (`z_accuracy_ratio_vs_first`: PTSMC's steady max |e_z| on [10, 20] s over RBF-PTSMC's),
    recomputed from the independent steady errors. The ratio's tolerance follows from the
    two errors' (each within TIGHT_M): δr ≤ r (δa/a + δb/b)."""
    scen = SCEN / "paper-4.2.toml"
    _run(BIN, scen, tmp_path / "run", {})
    cols = ["x", "y", "z", "roll", "pitch", "fz_hat", "thrust"]
    steady = {}
    for variant, job in (("ptsmc", ""), ("rbf-ptsmc", "/rbf")):
        (flown,) = flights["test_42_full_runs_metrics_and_rbf_ratio" + job].result()
        folder = tmp_path / "run" / variant
        assert_within(difference(read_timeseries(folder), flown["sampled"], cols), tight(cols), f"§4.2 {variant}")
        _summary_case(flown, folder, TIGHT_METRICS, f"§4.2 {variant}, 20 s")
        steady[variant] = float(flown["summary"]["tracking"]["steady_max_abs_ez"][0])
        if variant == "rbf-ptsmc":
            assert flown["summary"]["tracking"]["max_abs_weight"][0] > 0.3  # the estimator is exercised
    comparison = read_json(tmp_path / "run" / "comparison.json")
    theirs = {v["name"]: v for v in comparison["variants"]}["rbf-ptsmc"]["z_accuracy_ratio_vs_first"]
    mine = steady["ptsmc"] / steady["rbf-ptsmc"]
    bound = mine * (TIGHT_M / steady["ptsmc"] + TIGHT_M / steady["rbf-ptsmc"])
    print(f"RBF ratio: skyform {theirs:.12f}, independent {mine:.12f} (|diff| {abs(theirs - mine):.1e}, tolerance {bound:.1e})")
    assert abs(theirs - mine) <= bound
    assert 1.2 < mine < 3.0  # the README's 1.6×, not the paper's 200×


def test_43_full_run_and_metrics(tmp_path, flights):
    """§4.3, the shipped file for its full 200 s (head-on rule, RBF-PTSMC with the
    disturbance, three obstacles): the trajectories (every 100th step) — tight until 50 s,
    within the measured sensitivity spread (SPREAD_43) over the whole run — and every
    per-agent number of summary.json (tracking, min clearance to each sphere flown and
    planned, plan offsets, max ‖Γ‖, the 49.3 s stall and `stuck`, capture, path lengths,
    vf_steps), the virtual-force activations and the (empty) encounter list."""
    scen = SCEN / "paper-4.3.toml"
    _run(BIN, scen, tmp_path / "run", {})
    (flown,) = flights["test_43_full_run_and_metrics"].result()
    theirs = read_timeseries(tmp_path / "run")
    cols = ["x", "y", "z", "roll", "pitch", "xd", "yd", "zd", "fz_hat", "thrust"]
    assert_within(difference(theirs, flown["sampled"], cols, t_max=50.0), tight(cols), "§4.3, t ≤ 50 s")
    kind = {"roll": "att", "pitch": "att", "fz_hat": "fz", "thrust": "thrust", "xd": "plan", "yd": "plan",
            "zd": "plan"}
    spread = {c: SPREAD_43[kind.get(c, "pos")] for c in cols}
    assert_within(difference(theirs, flown["sampled"], cols), spread, "§4.3, 200 s")
    summary, _ = _summary_case(flown, tmp_path / "run", SPREAD_43, "§4.3, 200 s")
    f0 = summary["agents"][0]["formation"]
    print(f"§4.3: longest stall {f0['longest_stall']} s, closest planned approach to a sphere "
          f"{f0['min_planned_surface_distance'][0]} m, max ‖Γ‖ {f0['max_planned_acceleration']} m/s²")
    assert f0["stuck"] and f0["longest_stall"] > 40.0  # the stall is really there (errata 15)
    # the stall metric tells the readings of "barely moving" apart (docs/crosscheck.md, Metrics)
    readings = flown["stall_readings"]
    print("§4.3 longest stall under the other readings:", {k: v.tolist() for k, v in readings.items()})
    assert abs(readings["stall_speed"][0] - f0["longest_stall"]) > 1.0
    assert abs(readings["stall_span"][0] - f0["longest_stall"]) > 0.5e-3


def test_keep_right_encounters(tmp_path, flights):
    """The default `keep-right` rule, written from docs/encounters.md and docs/model.md
    §3.10 (not from skyform's code), on four shipped encounters shortened to 45 s: the
    head-on swap, four agents swapping on a circle (six encounters), the head-on swap
    with a 0.5 m lateral offset (asymmetric: passing on the right widens it), and two
    agents swapping through five spheres (the K4 obstacle slide). Trajectories to the tight
    tolerances and every number of summary.json, with the encounters (closest distance,
    delays) and the virtual-force activations."""
    folders = {}
    procs = []
    for f, v in ENCOUNTERS:
        folders[(f, v)] = tmp_path / f.replace(".toml", "")
        procs.append(_run(BIN, SCEN / f, folders[(f, v)], ENCOUNTER_SETS, wait=False))
    for p in procs:
        finish(p)
    flown = flights["test_keep_right_encounters"].result()
    cols = ["x", "y", "z", "roll", "pitch", "xd", "yd", "zd", "fz_hat", "thrust"]
    closest = {}
    for (f, v), mine in zip(ENCOUNTERS, flown):
        folder = folders[(f, v)] / v if v != "default" else folders[(f, v)]
        case = f"keep-right {f}/{v}"
        assert_within(difference(read_timeseries(folder), mine["sampled"], cols), tight(cols), case)
        summary, _ = _summary_case(mine, folder, TIGHT_METRICS, case)
        closest[(f, v)] = [e["closest"] for e in summary["encounters"]]
        assert summary["vf_activations"], f"{case}: the virtual force is not exercised"
    print("keep-right closest approaches (skyform):", closest)
    assert len(closest[("encounter-circle.toml", "n4")]) == 6
    assert all(c for k, c in closest.items() if k[0] != "encounter-obstacles.toml")
