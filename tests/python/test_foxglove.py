"""`skyform export RUN_DIR --mcap FILE` (docs/foxglove.md) read back by the `mcap` package
(Foxglove's own reader, tests/python/requirements.txt): the topics, their schemas and
message counts, and one pose against timeseries.csv. Without the package the test skips
locally and FAILS under CI=true. It uses the release binary (target/release/skyform).
"""

import csv
import json
import math
import os
import subprocess
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BINARY = ROOT / "target" / "release" / "skyform"
CI = os.environ.get("CI") == "true"


def require(ok, what):
    if not ok:
        if CI:
            pytest.fail(f"{what}; under CI=true a missing tool fails the test")
        pytest.skip(what)


def skyform(*args):
    require(BINARY.is_file(), f"{BINARY} is missing (run `cargo build --release`)")
    r = subprocess.run([str(BINARY), *args], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, f"skyform {' '.join(args)} exited {r.returncode}:\n{r.stderr}"
    return r


def quaternion_zyx(roll, pitch, yaw):
    """[x, y, z, w] of R_z(yaw) R_y(pitch) R_x(roll), as a product of axis rotations."""

    def mul(a, b):
        ax, ay, az, aw = a
        bx, by, bz, bw = b
        return (
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        )

    qz = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
    qy = (0.0, math.sin(pitch / 2), 0.0, math.cos(pitch / 2))
    qx = (math.sin(roll / 2), 0.0, 0.0, math.cos(roll / 2))
    return mul(mul(qz, qy), qx)


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    try:
        from mcap.reader import make_reader
    except ImportError:
        require(False, "the Python package mcap is missing (tests/python/requirements.txt)")
    tmp = tmp_path_factory.mktemp("foxglove")
    run = tmp / "run"
    skyform(
        "run",
        "scenarios/paper-4.3-detour.toml",
        "--set",
        "simulation.duration=4",
        "--out",
        str(run),
        "-q",
    )
    path = tmp / "run.mcap"
    skyform("export", str(run), "--mcap", str(path))
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [
            (channel.topic, schema.name, schema.encoding, channel.message_encoding,
             message.log_time, json.loads(message.data))
            for schema, channel, message in reader.iter_messages(log_time_order=True)
        ]
    with open(run / "timeseries.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    summary_json = json.loads((run / "summary.json").read_text())
    return summary, messages, rows, summary_json


def test_every_topic_has_one_message_per_frame_with_foxglove_schemas(exported):
    summary, messages, rows, s = exported
    agents = len(s["agents"])
    frames = len(rows) // agents
    assert (agents, frames) == (3, 41)  # 4 s every 0.1 s
    counts = Counter(m[0] for m in messages)
    want = {"/tf": agents * frames, "/scene": 2}
    for a in range(agents):
        want[f"/agent{a}/pose"] = frames
        want[f"/agent{a}/signals"] = frames
    assert dict(counts) == want
    # the file's own statistics agree with what was read
    assert summary.statistics.message_count == sum(want.values())
    schemas = {m[0]: m[1] for m in messages}
    assert schemas["/tf"] == "foxglove.FrameTransform"
    assert schemas["/agent1/pose"] == "foxglove.PoseInFrame"
    assert schemas["/scene"] == "foxglove.SceneUpdate"
    assert schemas["/agent0/signals"] == "skyform.Signals"
    assert {m[2] for m in messages} == {"jsonschema"}
    assert {m[3] for m in messages} == {"json"}


def test_a_pose_matches_timeseries_csv(exported):
    _, messages, rows, _ = exported
    # agent 2 at t = 2.5 s
    row = next(r for r in rows if r["agent"] == "2" and math.isclose(float(r["t"]), 2.5))
    poses = [m for m in messages if m[0] == "/agent2/pose" and m[4] == 2_500_000_000]
    assert len(poses) == 1
    msg = poses[0][5]
    assert msg["timestamp"] == {"sec": 2, "nsec": 500_000_000}
    assert msg["frame_id"] == "world"
    p = msg["pose"]["position"]
    assert (p["x"], p["y"], p["z"]) == (float(row["x"]), float(row["y"]), float(row["z"]))
    q = msg["pose"]["orientation"]
    want = quaternion_zyx(float(row["roll"]), float(row["pitch"]), float(row["yaw"]))
    for got, w in zip((q["x"], q["y"], q["z"], q["w"]), want):
        assert abs(got - w) < 1e-12
    # the transform of the same agent and time carries the same pose
    tfs = [m[5] for m in messages if m[0] == "/tf" and m[4] == 2_500_000_000
           and m[5]["child_frame_id"] == "agent2"]
    assert len(tfs) == 1 and tfs[0]["translation"] == p and tfs[0]["rotation"] == q
    # and the signals message holds the row's columns
    sig = next(m[5] for m in messages if m[0] == "/agent2/signals" and m[4] == 2_500_000_000)
    assert sig["ez"] == float(row["ez"]) and sig["fz_hat"] == float(row["fz_hat"])


def test_the_scene_holds_the_obstacles_and_every_path(exported):
    _, messages, rows, s = exported
    scenes = [m[5] for m in messages if m[0] == "/scene"]
    entities = [e for sc in scenes for e in sc["entities"]]
    obstacles = [e for e in entities if e["id"].startswith("obstacle")]
    assert len(obstacles) == len(s["parameters"]["obstacles"]) == 3
    for e, o in zip(obstacles, s["parameters"]["obstacles"]):
        sphere = e["spheres"][0]
        c = sphere["pose"]["position"]
        assert [c["x"], c["y"], c["z"]] == o["center"]
        assert sphere["size"]["x"] == 2 * o["radius"]
    lines = {e["id"]: e["lines"][0]["points"] for e in entities if e["lines"]}
    assert sorted(lines) == sorted(
        f"agent{a}/{k}" for a in range(3) for k in ("flown", "planned", "reference")
    )
    flown = lines["agent1/flown"]
    mine = [r for r in rows if r["agent"] == "1"]
    assert len(flown) == len(mine)  # 41 points: under the 1024-point budget, none dropped
    assert flown[-1] == {"x": float(mine[-1]["x"]), "y": float(mine[-1]["y"]),
                         "z": float(mine[-1]["z"])}
