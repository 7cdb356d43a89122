"""`skyform serve` (docs/mavlink.md) flown by real MAVLink clients over loopback.

MAVSDK (the `mavsdk` 4.1.0 wheel: the native binding with its bundled C++ library) flies
agent 1 of scenarios/serve-single.toml through arming, takeoff, offboard and landing at
wall-clock pace; pymavlink 2.4.50 uploads a 4-waypoint mission to the leader of
scenarios/serve-formation.toml in lockstep and watches the followers hold their slots.
Both packages come from tests/python/requirements.txt; without them the module fails to
import, which fails the run (never a skip). The binary is target/release/skyform (built by
scripts/test) or $SKYFORM_BIN. Every wait is bounded in time and count.
"""

import json
import math
import os
import signal
import subprocess
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")

from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk  # noqa: E402
from mavsdk.plugins.action import Action  # noqa: E402
from mavsdk.plugins.offboard import Offboard, PositionNedYaw  # noqa: E402
from mavsdk.plugins.telemetry import Telemetry  # noqa: E402
from pymavlink import mavutil  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
BINARY = Path(os.environ.get("SKYFORM_BIN", ROOT / "target" / "release" / "skyform"))
STEP = 31010  # MAV_CMD_USER_1: advance a lockstep server by param1 seconds
EARTH_RADIUS = 6_371_000.0


def start(scenario, port, out, *extra):
    assert BINARY.is_file(), f"{BINARY} is missing: build it (scripts/test does) or set SKYFORM_BIN"
    cmd = [str(BINARY), "serve", str(ROOT / "scenarios" / scenario),
           "--mavlink", f"udp:127.0.0.1:{port}", "--out", str(out), "--quiet", *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def stop(server, timeout=60):
    """Ctrl-C, then the outputs are written; returns (code, stdout, stderr)."""
    if server.poll() is None:
        server.send_signal(signal.SIGINT)
    try:
        out, err = server.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        server.kill()
        out, err = server.communicate(timeout=10)
    return server.returncode, out, err


def wait_for(predicate, timeout, what, every=0.05):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(every)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def test_mavsdk_flies_offboard_to_5_0_minus_2(tmp_path):
    port = 34540
    server = start("serve-single.toml", port, tmp_path / "out", "--duration", "300")
    mav = None
    try:
        mav = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        assert mav.add_any_connection(f"udpin://127.0.0.1:{port}") == ConnectionResult.SUCCESS
        system = mav.first_autopilot(30.0)
        assert system is not None, "no autopilot heartbeat within 30 s"
        telemetry, action, offboard = Telemetry(system), Action(system), Offboard(system)
        wait_for(telemetry.health_all_ok, 30, "health_all_ok")

        action.set_takeoff_altitude(2.0)
        action.arm()
        action.takeoff()

        def down():
            return telemetry.position_velocity_ned().position.down_m

        wait_for(lambda: abs(down() + 2.0) < 0.2 and telemetry.in_air(), 40, "2 m after takeoff")

        offboard.set_position_ned(PositionNedYaw(0.0, 0.0, -2.0, 0.0))
        offboard.start()
        offboard.set_position_ned(PositionNedYaw(5.0, 0.0, -2.0, 0.0))

        def error():
            p = telemetry.position_velocity_ned().position
            return math.dist((p.north_m, p.east_m, p.down_m), (5.0, 0.0, -2.0))

        def settled():
            v = telemetry.position_velocity_ned().velocity
            return error() < 0.2 and math.hypot(v.north_m_s, v.east_m_s, v.down_m_s) < 0.1

        wait_for(settled, 40, "(5, 0, -2) NED within 0.2 m, at rest")
        worst = 0.0
        for _ in range(20):  # and it stays there for a second
            worst = max(worst, error())
            time.sleep(0.05)
        assert worst < 0.2, worst
        offboard.stop()

        action.land()
        wait_for(lambda: not telemetry.in_air(), 60, "on the ground after land")
        if telemetry.armed():
            action.disarm()
        wait_for(lambda: not telemetry.armed(), 10, "disarmed")
        assert abs(down()) < 0.1
    finally:
        if mav is not None:
            mav.destroy()
        code, out, err = stop(server)
    assert code == 0, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["scenario"] == "serve-single"
    assert (tmp_path / "out" / "timeseries.csv").stat().st_size > 0


class Link:
    """A pymavlink connection that keeps what it read while waiting for an ACK."""

    def __init__(self, port):
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               dialect="common")
        self.backlog = []
        self.target = 1

    def command(self, cmd, *params, timeout=30.0):
        p = list(params) + [0.0] * (7 - len(params))
        self.conn.mav.command_long_send(self.target, 1, cmd, 0, *p)
        end = time.monotonic() + timeout
        while time.monotonic() < end and len(self.backlog) < 1_000_000:
            m = self.conn.recv_match(blocking=True, timeout=0.5)
            if m is None:
                continue
            if m.get_type() == "COMMAND_ACK" and m.command == cmd:
                return m.result
            self.backlog.append(m)
        raise AssertionError(f"no COMMAND_ACK for {cmd} within {timeout} s")

    def step(self, seconds, tries=30):
        """A lockstep step (param2: a new request id), resent with the same id until its
        COMMAND_ACK (result_param2 = the id) comes: the server steps each id once."""
        self.request = getattr(self, "request", 0) + 1
        for _ in range(tries):
            self.conn.mav.command_long_send(self.target, 1, STEP, 0, seconds, self.request,
                                            0, 0, 0, 0, 0)
            end = time.monotonic() + 2.0
            while time.monotonic() < end and len(self.backlog) < 1_000_000:
                m = self.conn.recv_match(blocking=True, timeout=0.5)
                if m is None:
                    continue
                if (m.get_type() == "COMMAND_ACK" and m.command == STEP
                        and m.result_param2 == self.request):
                    return m.result
                self.backlog.append(m)
        raise AssertionError(f"no COMMAND_ACK for step {self.request}")

    def drain(self, limit=100_000):
        """Everything read so far and waiting now (bounded)."""
        out, self.backlog = self.backlog, []
        for _ in range(limit):
            m = self.conn.recv_match(blocking=False)
            if m is None:
                break
            out.append(m)
        return out

    def wait(self, types, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.conn.recv_match(type=types, blocking=True, timeout=0.5)
            if m is not None:
                return m
        return None


def last_position(messages):
    pos = [m for m in messages if m.get_type() == "LOCAL_POSITION_NED"]
    return (pos[-1].x, pos[-1].y, pos[-1].z) if pos else None


def test_pymavlink_mission_keeps_the_formation(tmp_path):
    base = 34640
    server = start("serve-formation.toml", base, tmp_path / "out", "--lockstep")
    links = []
    try:
        for i in range(3):
            link = Link(base + i)
            link.target = i + 1
            assert link.conn.wait_heartbeat(timeout=30) is not None, f"no heartbeat from agent {i}"
            links.append(link)
        leader = links[0]
        assert leader.command(512, 242) == 0  # REQUEST_MESSAGE HOME_POSITION
        home = next((m for m in leader.drain() if m.get_type() == "HOME_POSITION"), None)
        home = home or leader.wait("HOME_POSITION", 10)
        assert home is not None
        lat0, lon0 = home.latitude * 1e-7, home.longitude * 1e-7

        def latlon(north, east):
            return (lat0 + math.degrees(north / EARTH_RADIUS),
                    lon0 + math.degrees(east / (EARTH_RADIUS * math.cos(math.radians(lat0)))))

        waypoints = [(0.0, 0.0), (8.0, 0.0), (8.0, 6.0), (0.0, 6.0)]
        leader.conn.mav.mission_count_send(1, 1, len(waypoints), 0)
        acked = None
        for _ in range(100):
            m = leader.wait(["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], 5)
            assert m is not None, "the mission upload stalled"
            if m.get_type() == "MISSION_ACK":
                acked = m.type
                break
            lat, lon = latlon(*waypoints[m.seq])
            leader.conn.mav.mission_item_int_send(
                1, 1, m.seq, mavutil.mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                mavutil.mavlink.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.3, 0.0, float("nan"),
                int(round(lat * 1e7)), int(round(lon * 1e7)), 3.0, 0)
        assert acked == mavutil.mavlink.MAV_MISSION_ACCEPTED

        assert leader.command(400, 1.0) == 0  # arm
        assert leader.command(176, 1.0, 4.0, 4.0) == 0  # AUTO.MISSION
        # offsets of the followers from the leader, NED (the scenario's ENU offsets)
        slots = [(0.0, 0.0, 0.0), (-3.0, -3.0, 0.0), (-3.0, 3.0, 0.0)]
        reached, worst, samples, top = set(), 0.0, 0, 0.0
        for _ in range(400):  # at most 200 simulated seconds
            assert leader.step(0.5) == 0
            got = [link.drain() for link in links]
            reached |= {m.seq for m in got[0] if m.get_type() == "MISSION_ITEM_REACHED"}
            pos = [last_position(g) for g in got]
            if all(p is not None for p in pos):
                # each vehicle reports in its own local frame (origin: where it started)
                absolute = [tuple(p[k] + s[k] for k in range(3)) for p, s in zip(pos, slots)]
                for i in (1, 2):
                    rel = [absolute[i][k] - absolute[0][k] for k in range(3)]
                    worst = max(worst, math.dist(rel, slots[i]))
                samples += 1
                top = max(top, -pos[0][2])
            if reached >= {0, 1, 2, 3}:
                break
        assert reached >= {0, 1, 2, 3}, f"reached {sorted(reached)}"
        assert samples > 20 and top > 2.5
        assert worst < 0.5, f"a follower strayed {worst:.3f} m from its slot"
        assert leader.command(21) == 0  # land
        p = None
        for _ in range(60):
            assert leader.step(0.5) == 0
            p = last_position(leader.drain()) or p
            if p is not None and abs(p[2]) < 0.05:
                break
        assert p is not None and abs(p[2]) < 0.05
    finally:
        for link in links:
            link.conn.close()
        code, out, err = stop(server)
    assert code == 0, err
    assert (tmp_path / "out" / "timeseries.csv").stat().st_size > 0
