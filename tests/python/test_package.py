"""The `skyform` Python package (crates/skyform-py, python/skyform) against the command line.

`Run.summary` must equal summary.json and `Run.timeseries` must equal timeseries.csv (the
CSV prints Rust's shortest round-trip form, so "to the printed precision" is exactly), for
every shipped scenario and variant; Sim/Batch must step the same world; bad input from
Python must raise an exception with a message, never abort the process.
"""

from __future__ import annotations

import csv
import json
import pickle
import subprocess
from pathlib import Path

import numpy as np
import pytest

import skyform

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "skyform"
SCEN = ROOT / "scenarios"

# Every scenario in scenarios/ is checked (the folder is read, so new ones join by
# themselves). To keep the cost bounded, a scenario whose longest variant needs more than
# BUDGET agent-steps is run by both sides with `--set simulation.duration=D`, D chosen so
# that it fits (at about 1 M agent-steps/s per side, a few seconds); today that shortens
# swarm-1000 (1 000 agents × 30 000 steps) to 2 s, which still crosses its first output
# rows, the obstacle field's approach and every metric. All others run at full duration.
BUDGET = 2_000_000


def shortened(scenario: "skyform.Scenario") -> dict[str, str]:
    """The --set overrides that bound the cost of `scenario` (empty when it fits)."""
    worst, dt = 0.0, None
    for v in scenario.variants:
        sim = scenario.parameters(v)["simulation"]
        steps = sim["duration"] / sim["dt"]
        if scenario.agents(v) * steps > worst:
            worst, dt, agents = scenario.agents(v) * steps, sim["dt"], scenario.agents(v)
    if worst <= BUDGET:
        return {}
    return {"simulation.duration": repr(round(BUDGET / agents * dt, 6))}


def cli_run(scenario: Path, out: Path, sets: dict[str, str]) -> None:
    assert BIN.exists(), f"{BIN} is missing: build it with `cargo build --release --bin skyform`"
    args = [str(BIN), "run", str(scenario), "--out", str(out), "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    proc = subprocess.run(args, capture_output=True, text=True)
    assert proc.returncode in (0, 3), proc.stderr


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    return {h: data[:, i] for i, h in enumerate(head)}


@pytest.mark.parametrize("name", sorted(p.name for p in SCEN.glob("*.toml")))
def test_run_equals_the_command_line(name: str, tmp_path: Path) -> None:
    path = SCEN / name
    scenario = skyform.Scenario.load(path)
    sets = shortened(scenario)
    cli_run(path, tmp_path / "out", sets)
    for k, v in sets.items():
        scenario.set(k, float(v))
    multi = len(scenario.variants) > 1 or (tmp_path / "out" / "default").exists()
    for variant in scenario.variants:
        folder = tmp_path / "out" / variant if (tmp_path / "out" / variant).is_dir() else tmp_path / "out"
        expected = json.loads((folder / "summary.json").read_text())
        run = skyform.run(scenario, variant=variant if len(scenario.variants) > 1 else None)
        assert run.summary == expected, f"{name} / {variant}: summary differs"
        assert run.status == expected["status"]
        csv_cols = read_csv(folder / "timeseries.csv")
        ts = run.timeseries
        assert list(ts) == list(csv_cols), "same columns in the same order"
        for col, want in csv_cols.items():
            got = np.asarray(ts[col], dtype=float)
            # bit-equal: the CSV holds each f64 in its shortest round-trip form
            assert got.shape == want.shape and np.array_equal(got, want, equal_nan=True), (
                f"{name} / {variant}: column {col} differs"
            )
    assert multi == (len(scenario.variants) > 1)


def test_set_is_the_command_line_s_set(tmp_path: Path) -> None:
    path = SCEN / "paper-4.1-ptsmc.toml"
    cli_run(path, tmp_path / "cli", {"controller.filter.omega": "80", "simulation.duration": "3.0"})
    s = skyform.Scenario.load(path).set("controller.filter.omega", 80).set("simulation.duration", 3)
    assert skyform.run(s).summary == json.loads((tmp_path / "cli" / "summary.json").read_text())
    base = skyform.run(skyform.Scenario.load(path).set("simulation.duration", 3)).summary
    assert base["parameters"]["controller"]["filter"]["omega"] != 80, "the override changed something"


def test_errors_carry_the_command_line_s_message(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text("[vehicle]\nmass = -1.0\n")
    proc = subprocess.run([str(BIN), "run", str(bad), "--out", str(tmp_path / "o")], capture_output=True, text=True)
    assert proc.returncode == 2
    with pytest.raises(skyform.ScenarioError) as e:
        skyform.Scenario.load(bad)
    assert str(e.value) in proc.stderr, (str(e.value), proc.stderr)
    assert "vehicle.mass" in str(e.value) and f"{bad}:2:" in str(e.value)
    with pytest.raises(skyform.ScenarioError, match="not TOML|expected|invalid"):
        skyform.Scenario.from_toml("[simulation\n")


def test_bad_input_raises_with_a_message() -> None:
    s = skyform.Scenario.load(SCEN / "paper-4.1-ptsmc.toml")
    cases = [
        (lambda: s.set("controller.filter.omega", float("nan")), skyform.ScenarioError, "finite"),
        (lambda: s.set("controller.filter.omega", -5), skyform.ScenarioError, "out of range"),
        (lambda: s.set("controller.nope", 1), skyform.ScenarioError, "unknown field"),
        (lambda: s.set("controller.filter.omega", "fast"), skyform.ScenarioError, "omega"),
        (lambda: s.set("controller.filter.omega", object()), TypeError, "cannot set"),
        (lambda: s.set("seed", 2**70), ValueError, "64 bits"),
        (lambda: skyform.run(s, variant="nope"), KeyError, "no variant"),
        (lambda: skyform.run(s, threads=0), ValueError, "at least 1"),
        (lambda: skyform.run("not a scenario"), TypeError, "Scenario"),
        (lambda: skyform.Sim(s, control="torque"), ValueError, "control"),
        (lambda: skyform.Sim(s).step(1, command=np.zeros((1, 3))), ValueError, "without control"),
        (lambda: skyform.Sim(s, control="u").step(1, command=np.zeros((2, 3))), ValueError, "shape"),
        (lambda: skyform.Sim(s, control="full").step(1, command=np.zeros((1, 3))), ValueError, "shape"),
        (lambda: skyform.Sim(s, control="u").step(1, command=[[np.nan, 0, 9.8]]), ValueError, "finite"),
        (lambda: skyform.Sim(s, control="u").step(1, command="abc"), TypeError, "numbers"),
        (lambda: skyform.Sim(s, control="u").step(-1), OverflowError, "negative|unsigned|convert"),
        (lambda: skyform.Sim(s).reset(seed=-1), ValueError, "seed"),
        (lambda: skyform.Sim(s).reset(initial=np.zeros((1, 11))), ValueError, "shape"),
        (lambda: skyform.Sim(s).reset(initial=np.full((1, 12), np.inf)), ValueError, "finite"),
        (lambda: skyform.Batch(s, worlds=0), ValueError, "worlds"),
        (lambda: skyform.Batch(s, worlds=2).reset(worlds=[5]), ValueError, "world 5"),
        (lambda: skyform.Batch(s, worlds=2).reset(seed=[1]), ValueError, "entries"),
        (lambda: skyform.Batch(s, worlds=2, control="delta_u").step(command=np.zeros((1, 1, 3))), ValueError, "shape"),
    ]
    for k, (call, exc, msg) in enumerate(cases):
        with pytest.raises(exc, match=msg):
            call()
    # a failed set leaves the scenario as it was
    assert s.overrides == []
    assert skyform.run(s.copy().set("simulation.duration", 0.05)).status == "completed"


def test_int64_and_read_only_arrays_are_accepted() -> None:
    s = skyform.Scenario.load(SCEN / "paper-4.1-ptsmc.toml")
    a, b = skyform.Sim(s, control="delta_u"), skyform.Sim(s, control="delta_u")
    ro = np.zeros((1, 3))
    ro.setflags(write=False)  # what ray.get returns
    a.step(5, command=np.zeros((1, 3), dtype=np.int64))
    b.step(5, command=ro)
    assert np.array_equal(a.state(), b.state())


def test_sim_steps_the_run_s_world() -> None:
    # the chain's own control through Sim gives exactly timeseries.csv's states
    s = skyform.Scenario.load(SCEN / "paper-4.1-ptsmc.toml").set("simulation.duration", 1.0)
    ts = skyform.run(s).timeseries
    sim = skyform.Sim(s)
    every = int(s.parameters()["simulation"]["output_every"])
    for row in range(1, 6):
        sim.step(every)
        got = sim.state()[0]
        want = [ts[c][row] for c in ("x", "y", "z", "vx", "vy", "vz", "roll", "pitch", "yaw")]
        assert np.array_equal(got[:9], want), row
        assert sim.t == pytest.approx(ts["t"][row], abs=1e-12)
        assert np.array_equal(sim.desired()[0, :3], [ts[c][row] for c in ("xd", "yd", "zd")])
    # the command applied over the last step is the one the run recorded at that step
    sim2 = skyform.Sim(s)
    sim2.step(every + 1)
    # (the last evaluation was at step `every`, which is row 1)
    assert np.array_equal(sim2.command()[0, :3], [ts[c][1] for c in ("ux", "uy", "uz")])
    assert sim2.command()[0, 3] == ts["thrust"][1]


def test_external_control_feeds_the_inner_loops() -> None:
    s = skyform.Scenario.load(SCEN / "paper-4.1-ptsmc.toml").set("simulation.duration", 1.0)
    plain, zero = skyform.Sim(s), skyform.Sim(s, control="delta_u")
    plain.step(300)
    zero.step(300, command=np.zeros((1, 3)))
    assert np.array_equal(plain.state(), zero.state()), "a zero correction changes nothing"
    # U given by Python: hover at the start point, U = (0, 0, g + k·(z_ref − z)) — the inner
    # loops must turn it into thrust along z and keep the attitude level
    hover = skyform.Scenario.from_toml('[reference]\nkind = "hover"\nposition = [0.0, 0.0, 1.0]\n[initial]\nposition = [0.0, 0.0, 0.0]\n')
    sim = skyform.Sim(hover, control="u")
    g = 9.81
    for _ in range(6000):
        z, vz = sim.state()[0, 2], sim.state()[0, 5]
        sim.step(1, command=[[0.0, 0.0, g + 4.0 * (1.0 - z) - 4.0 * vz]])
    st = sim.state()[0]
    # a PD loop of ω = 2 rad/s, ζ = 1 leaves (1 + ωt)·e^(−ωt) = 8e-5 of the 1 m step at
    # 6 s; what is left is the plant's drag and g = 9.81 vs the model's (a few mm)
    assert abs(st[2] - 1.0) < 0.01, st
    assert np.max(np.abs(st[[0, 1, 6, 7]])) < 1e-9, "no horizontal motion, level"
    assert sim.command()[0, 3] > 0
    # full command: torque about roll only makes the vehicle roll, the other axes stay still
    full = skyform.Sim(hover, control="full")
    m = hover.parameters()["vehicle"]["mass"]
    full.step(100, command=[[m * 9.8, 1.0, 0.0, 0.0]])
    st = full.state()[0]
    assert st[6] > 1e-3 and abs(st[7]) < 1e-12 and abs(st[8]) < 1e-12, st


CRAZYFLIE = '[vehicle]\npreset = "crazyflie"\n[reference]\nkind = "hover"\nposition = [0.0, 0.0, 0.0]\n'


def test_rotor_speeds_drive_the_rotor_model() -> None:
    # control="rotors" on the crazyflie preset (rotor-speed model, RotorPy's numbers):
    # four rotors at the hover speed ω_h = √(m g / 4 k_η) hold it at rest; 10 % more on
    # rotors 1 and 3 (one diagonal, one spin direction) and 10 % less on 2 and 4 keeps T = Σ k_η ω² within 1 % of m g but yaws it, and neither rolls
    # nor pitches it beyond round-off (the pairs sit symmetrically on the X)
    s = skyform.Scenario.from_toml(CRAZYFLIE)
    v = s.parameters()["vehicle"]
    k, m, g = v["rotors"]["thrust_coefficient"], v["mass"], v["gravity"]
    wh = np.sqrt(m * g / (4 * k))
    sim = skyform.Sim(s, control="rotors")
    sim.step(1000, command=np.full((1, 4), wh))
    st = sim.state()[0]
    assert np.max(np.abs(st)) < 1e-9, st
    assert sim.command()[0, 3] == pytest.approx(m * g, rel=1e-12)
    yaw = skyform.Sim(s, control="rotors")
    yaw.step(200, command=[[1.1 * wh, 0.9 * wh, 1.1 * wh, 0.9 * wh]])
    st = yaw.state()[0]
    assert abs(st[8]) > 1e-3, "yawed"
    assert max(abs(st[6]), abs(st[7])) < 1e-9, "no roll or pitch"
    assert abs(st[2]) < 1e-2, "thrust ≈ m g: altitude nearly held (0.01 m over 0.2 s)"
    # Batch with rotor commands equals Sims with the same commands
    b = skyform.Batch(s, worlds=3, control="rotors")
    cmd = np.array([[[wh, wh, wh, wh]], [[1.1 * wh, 0.9 * wh, 1.1 * wh, 0.9 * wh]], [[1.05 * wh] * 4]])
    b.step(200, command=cmd)
    assert np.array_equal(b.state()[1], yaw.state())
    assert b.state()[2, 0, 2] > 0.01, "5 % more speed (10 % more thrust) climbs"


def test_rotor_commands_are_checked() -> None:
    s = skyform.Scenario.from_toml(CRAZYFLIE)
    top = s.parameters()["vehicle"]["rotors"]["max_speed"]
    sim = skyform.Sim(s, control="rotors")
    before = sim.state().copy()
    cases = [
        (lambda: sim.step(1, command=np.zeros((1, 3))), ValueError, "shape"),
        (lambda: sim.step(1, command=np.zeros((2, 4))), ValueError, "shape"),
        (lambda: sim.step(1, command=[[np.nan, 1.0, 1.0, 1.0]]), ValueError, "finite"),
        (lambda: sim.step(1, command=[[1.0, np.inf, 1.0, 1.0]]), ValueError, "finite"),
        (lambda: sim.step(1, command=[[-1.0, 1.0, 1.0, 1.0]]), ValueError, "rotor speeds must lie"),
        (lambda: sim.step(1, command=[[top * 1.01, 1.0, 1.0, 1.0]]), ValueError, "max_speed"),
        (lambda: sim.step(1, command=[["a", "b", "c", "d"]]), TypeError, "numbers"),
        (lambda: sim.step(1, command={"a": 1}), TypeError, "numbers"),
        (lambda: skyform.Sim(skyform.Scenario.from_toml(""), control="rotors"), ValueError, "rotor-speed"),
        (lambda: skyform.Batch(skyform.Scenario.load(SCEN / "rigid-4.1.toml"), 2, "rigid-ideal", "rotors"),
         ValueError, "rotor-speed"),
        (lambda: skyform.Batch(s, worlds=2, control="rotors").step(command=np.zeros((2, 1, 3))), ValueError, "shape"),
    ]
    for call, exc, msg in cases:
        with pytest.raises(exc, match=msg) as e:
            call()
        if exc is ValueError and "rotor-speed" not in msg:
            # a refused command is the package's own ValueError subclass
            assert isinstance(e.value, skyform.CommandError), e.value
    assert sim.t == 0.0 and np.array_equal(sim.state(), before), "a refused command changes nothing"


def test_batch_equals_independent_sims() -> None:
    s = skyform.Scenario.load(SCEN / "paper-4.2.toml").set("simulation.duration", 1.0)
    b = skyform.Batch(s, worlds=8, variant="rbf-ptsmc")
    rng = np.random.default_rng(3)
    agents = s.agents("rbf-ptsmc")
    init = np.zeros((8, agents, 12))
    init[:, :, :3] = rng.uniform(-0.5, 0.5, (8, agents, 3))
    b.reset(seed=100, initial=init)
    alive = b.step(200)
    assert alive.shape == (8,) and alive.all()
    for w in (0, 5, 7):
        sim = skyform.Sim(s, variant="rbf-ptsmc")
        sim.reset(seed=100 + w, initial=init[w])
        sim.step(200)
        assert np.array_equal(sim.state(), b.state()[w]), w
    assert b.state().shape == (8, agents, 12)
    assert not np.array_equal(b.state()[0], b.state()[1]), "the worlds differ"
    assert np.allclose(b.t, 0.2)
    b.reset(worlds=[2])
    assert b.t[2] == 0.0 and b.t[3] == pytest.approx(0.2)


def test_divergence_is_a_result() -> None:
    s = skyform.Scenario.load(SCEN / "paper-4.1-ptsmc-faithful.toml")
    run = skyform.run(s)
    assert run.status == "diverged" and run.summary["divergence"]["t"] < 1.0
    sim = skyform.Sim(s)
    assert sim.step(5000) is False
    assert sim.divergence["t"] == pytest.approx(run.summary["divergence"]["t"])
    t = sim.t
    assert sim.step(10) is False and sim.t == t, "a diverged world does not move"


def test_pickle_threads_pandas_and_docs() -> None:
    s = skyform.Scenario.load(SCEN / "paper-4.1-ptsmc.toml").set("simulation.duration", 2.0)
    s2 = pickle.loads(pickle.dumps(s))
    assert s2.overrides == s.overrides and s2.name == s.name
    a = skyform.run(s2, threads=1).summary
    assert a == skyform.run(s, threads=2).summary
    df = skyform.run(s).to_pandas()
    assert list(df.columns)[:3] == ["t", "agent", "x"] and len(df) == 201
    for obj in (skyform.run, skyform.Sim, skyform.Batch, skyform.Scenario.set, skyform.Scenario.load):
        assert obj.__doc__ and len(obj.__doc__) > 40, obj
    assert (Path(skyform.__file__).parent / "_skyform.pyi").exists()
    # the stable-ABI build (abi3, CPython >= 3.9): one wheel for every CPython since 3.9
    assert Path(skyform._skyform.__file__).name.endswith(".abi3.so"), skyform._skyform.__file__
    assert "Run" in skyform.run.__doc__ and "Raises" in skyform.run.__doc__
    assert (Path(skyform.__file__).parent / "py.typed").exists()
