"""skyform.montecarlo: the rows of samples.csv locally and on a Ray cluster equal the
command line's `skyform montecarlo` exactly — also when a Ray worker is killed mid-run
(Ray retries its task, and a sample's draws depend on (seed, i) only)."""

from __future__ import annotations

import csv
import os
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest
import ray

import skyform

ROOT = Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "skyform"
SCENARIO = ROOT / "scenarios" / "montecarlo-4.1.toml"
SAMPLES, SEED = 24, 7


def cli_rows(tmp: Path, scenario: Path = SCENARIO, samples: int = SAMPLES,
             seed: int = SEED) -> dict[str, list[dict[str, str]]]:
    assert BIN.exists(), f"{BIN} is missing: build it with `cargo build --release --bin skyform`"
    out = tmp / "mc"
    proc = subprocess.run([str(BIN), "montecarlo", str(scenario), "--samples", str(samples), "--seed", str(seed),
                           "--out", str(out), "--quiet"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    rows = {}
    for v in skyform.Scenario.load(scenario).variants:
        folder = out / v if (out / v).is_dir() else out
        with open(folder / "samples.csv", newline="") as f:
            rows[v] = list(csv.DictReader(f))
    return rows


def same(py_rows: list[dict], csv_rows: list[dict[str, str]], samples: int = SAMPLES) -> None:
    assert len(py_rows) == len(csv_rows) == samples
    for p, c in zip(py_rows, csv_rows):
        assert list(p) == list(c), "the same columns in the same order"
        for k, text in c.items():
            v = p[k]
            if v is None:
                assert text == "", (k, text)
            elif isinstance(v, bool):
                assert text == str(v).lower(), (k, v, text)
            elif isinstance(v, str):
                assert text == v, (k, v, text)
            else:
                # the CSV holds Rust's shortest round-trip form: parsing it back is exact
                assert float(text) == v, (k, v, text)


@pytest.fixture(scope="module")
def expected(tmp_path_factory) -> dict:
    return cli_rows(tmp_path_factory.mktemp("cli"))


def test_local_rows_equal_the_command_line(expected) -> None:
    s = skyform.Scenario.load(SCENARIO)
    got = skyform.montecarlo(s, SAMPLES, SEED)
    assert set(got) == set(expected) and len(got) > 1, "montecarlo-4.1 compares variants"
    for v in expected:
        same(got[v], expected[v])
    one = skyform.montecarlo(s, SAMPLES, SEED, variant=s.variants[0], threads=1)
    assert one == got[s.variants[0]], "threads do not change rows"
    df = skyform.montecarlo(s, SAMPLES, SEED, dataframe=True)[s.variants[0]]
    assert len(df) == SAMPLES and list(df.columns) == list(expected[s.variants[0]][0])


def test_random_encounter_rows_equal_the_command_line(tmp_path: Path) -> None:
    # the encounter columns (deadlocked … path_overhead) follow the divergence columns
    scenario = ROOT / "scenarios" / "montecarlo-encounters.toml"
    expected = cli_rows(tmp_path, scenario, samples=4, seed=3)
    got = skyform.montecarlo(skyform.Scenario.load(scenario), 4, 3)
    assert set(got) == set(expected)
    for v in expected:
        assert list(expected[v][0])[-7:] == ["deadlocked", "captured", "violations", "crashed",
                                             "min_separation", "mean_delay", "path_overhead"]
        same(got[v], expected[v], samples=4)


def test_bad_montecarlo_input_raises() -> None:
    s = skyform.Scenario.load(SCENARIO)
    with pytest.raises(ValueError, match="samples"):
        skyform.montecarlo(s, -1, 0)
    with pytest.raises(ValueError, match="backend"):
        skyform.montecarlo(s, 2, 0, backend="spark")
    with pytest.raises(KeyError, match="no variant"):
        skyform.montecarlo(s, 2, 0, variant="nope")
    with pytest.raises(ValueError, match="sample index"):
        skyform._skyform.montecarlo_rows(s, [5], 2, 0)
    with pytest.raises(skyform.ScenarioError, match="position_error"):
        bad = s.copy().set("montecarlo.position_error", {"distribution": "uniform", "range": [5.0, 1.0]})
        skyform.montecarlo(bad, 2, 0)


def _shard_workers() -> list[int]:
    """PIDs of Ray workers executing a montecarlo task (Ray titles them ray::_shard)."""
    pids = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                cmd = (p / "cmdline").read_bytes()
            except OSError:
                continue
            if cmd.startswith(b"ray::_shard"):
                pids.append(int(p.name))
    return pids


def test_ray_rows_equal_the_command_line_when_a_worker_dies(expected) -> None:
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        s = skyform.Scenario.load(SCENARIO)
        result: dict = {}
        run = threading.Thread(target=lambda: result.update(
            rows=skyform.montecarlo(s, SAMPLES, SEED, backend="ray", tasks=6)))
        run.start()
        killed = None
        deadline = time.time() + 120
        while killed is None and run.is_alive() and time.time() < deadline:
            busy = _shard_workers()
            if busy:
                os.kill(busy[0], signal.SIGKILL)
                killed = busy[0]
            time.sleep(0.005)
        run.join(timeout=300)
        assert killed is not None, "no Ray worker was caught running a task"
        assert "rows" in result, "the run did not finish after the worker was killed"
        for v in expected:
            same(result["rows"][v], expected[v])
    finally:
        ray.shutdown()
