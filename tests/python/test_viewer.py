"""The offline replay (`skyform view`, docs/viewer.md) in a real headless Chromium.

Debian's `chromium` (installed by scripts/test) driven by Playwright; never a browser
download. Without chromium or Playwright the tests skip locally and FAIL under CI=true.
They use the release binary (target/release/skyform, built by scripts/test).

Set SKYFORM_VIEWER_SCREENSHOT=docs/figures/viewer.png to refresh the documentation's
screenshot from the §4.3 detour run.
"""

import csv
import io
import json
import math
import os
import re
import subprocess
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BINARY = ROOT / "target" / "release" / "skyform"
CHROMIUM = Path("/usr/bin/chromium")
CI = os.environ.get("CI") == "true"
FLAGS = [
    "--no-sandbox",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
]
BUDGET_BYTES = 20_000_000  # src/replay/mod.rs BUDGET_BYTES, documented in docs/viewer.md
# The swarm page must show its first frames within this time (documented in docs/viewer.md;
# measured ≈3 s on the 2-core CI machine with SwiftShader, so 60 s only catches a hang).
SWARM_OPEN_SECONDS = 60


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


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    require(CHROMIUM.is_file(), f"{CHROMIUM} is missing (apt-get install chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        require(False, "the Python package playwright is missing")
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=str(CHROMIUM),
            headless=True,
            args=FLAGS,
            viewport={"width": 1280, "height": 800},
        )
        yield ctx
        ctx.close()


class Page:
    """A replay page with every request and console error recorded."""

    def __init__(self, ctx, html, fragment=""):
        self.url = html.resolve().as_uri()
        self.fragment = fragment
        self.page = ctx.new_page()
        self.requests = []
        self.errors = []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on(
            "console",
            lambda m: self.errors.append(m.text) if m.type == "error" else None,
        )
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        # anything that is not the page itself is aborted (and recorded above)
        self.page.route(
            "**/*",
            lambda route: route.continue_()
            if route.request.url == self.url
            else route.abort(),
        )

    def open(self, timeout_s):
        start = time.monotonic()
        self.page.goto(self.url + self.fragment)
        self.page.wait_for_function(
            "window.skyformViewer && window.skyformViewer.state().rendered >= 2",
            timeout=timeout_s * 1000,
        )
        return time.monotonic() - start

    def external_requests(self):
        return [u for u in self.requests if u != self.url]

    def slide_to(self, t):
        # the real slider: set its value and fire the input event a drag fires
        self.page.eval_on_selector(
            "#time",
            "(el, t) => { el.value = String(t); el.dispatchEvent(new Event('input')); }",
            t,
        )
        self.page.wait_for_timeout(300)  # a few animation frames

    def canvas_pixels(self):
        from PIL import Image
        import numpy as np

        png = self.page.locator("#view canvas").screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def row_at(csv_path, t, agent):
    with open(csv_path, newline="") as f:
        for r in csv.DictReader(f):
            if int(r["agent"]) == agent and abs(float(r["t"]) - t) < 1e-9:
                return {k: float(v) for k, v in r.items()}
    raise AssertionError(f"no row t={t} agent={agent}")


@pytest.fixture(scope="module")
def detour(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "detour"
    skyform("run", "scenarios/paper-4.3-detour.toml", "--out", str(out), "--replay")
    return out


def test_detour_replay_is_offline_renders_moves_and_picks(browser, detour):
    import numpy as np

    html = detour / "replay.html"
    assert html.is_file()
    page = Page(browser, html)
    page.open(timeout_s=60)
    page.page.click("#play")  # it starts playing; pause for still pictures
    assert page.page.evaluate("window.skyformViewer.state().playing") is False

    page.slide_to(0)
    before = page.canvas_pixels()
    # a rendered scene, not a blank or lost WebGL context (one colour)
    colours = len(np.unique(before.reshape(-1, 3), axis=0))
    assert colours > 200, f"canvas has only {colours} colours"
    assert before.std() > 5.0, f"canvas is nearly uniform (std {before.std():.2f})"
    p0 = page.page.evaluate("window.skyformViewer.screenPosition(1)")

    page.slide_to(100)
    assert page.page.evaluate("window.skyformViewer.state().time") == 100
    assert "t = 100.00 s" in page.page.inner_text("#time-value")
    after = page.canvas_pixels()
    changed = int((np.abs(after - before).max(axis=2) > 40).sum())
    # three quadrotors drawn ≈9 m across at ≈400 m move ≈140 m: thousands of pixels
    assert changed > 500, f"only {changed} pixels changed between t = 0 and t = 100 s"
    p1 = page.page.evaluate("window.skyformViewer.screenPosition(1)")
    moved = math.hypot(p1["x"] - p0["x"], p1["y"] - p0["y"])
    assert moved > 50, f"agent 1 moved only {moved:.1f} px on screen"

    # click agent 1 where it is drawn; the panel shows its id and numbers
    page.page.mouse.click(p1["x"], p1["y"])
    assert page.page.inner_text("#pick-id") == "agent 1"
    r = row_at(detour / "timeseries.csv", 100.0, 1)
    err = math.dist((r["x"], r["y"], r["z"]), (r["xd"], r["yd"], r["zd"]))
    shown = float(page.page.inner_text("#pick-err").split()[0])
    # float32 positions of ~100 m carry ~1e-5 m; the display rounds to 3 significant digits
    assert abs(shown - err) <= max(0.005 * err, 2e-5), (shown, err)
    shown_obs = page.page.inner_text("#pick-obs")
    obstacles = [((0, 80, 80), 50), ((60, 120, 120), 50), ((-60, 120, 120), 50)]
    surface = min(math.dist((r["x"], r["y"], r["z"]), c) - rad for c, rad in obstacles)
    assert abs(float(shown_obs.split()[0]) - surface) < 0.01, (shown_obs, surface)
    acts = json.loads((detour / "summary.json").read_text())["vf_activations"]
    active = any(a["agent"] == 1 and a["start"] <= 100 <= a["end"] for a in acts)
    assert page.page.inner_text("#pick-vf") == ("obstacle: active" if active else "inactive")

    shot = os.environ.get("SKYFORM_VIEWER_SCREENSHOT")
    if shot:
        page.page.screenshot(path=str(ROOT / shot))
    assert page.errors == [], page.errors
    assert page.external_requests() == [], page.external_requests()
    assert page.requests == [page.url]


def test_swarm_1000_replay_is_under_budget_and_opens(browser, tmp_path):
    import numpy as np

    # shortened to 5 s of flight (11 frames) to keep CI time down; the full 30 s run
    # writes 61 frames (3.9 MB), see docs/viewer.md
    out = tmp_path / "swarm"
    skyform(
        "run", "scenarios/swarm-1000.toml", "--set", "simulation.duration=5",
        "--out", str(out), "--replay",
    )
    html = out / "replay.html"
    size = html.stat().st_size
    assert size <= BUDGET_BYTES, f"{size} bytes"
    page = Page(browser, html)
    seconds = page.open(timeout_s=SWARM_OPEN_SECONDS)
    print(f"swarm-1000 replay: {size} bytes, first frames after {seconds:.1f} s")
    assert page.page.evaluate("window.skyformViewer.agents") == 1000
    assert re.search(r"All 11 recorded frames", page.page.inner_text("#note"))
    # playback rate, reported, not asserted (software WebGL on a shared 2-core machine)
    r0 = page.page.evaluate("window.skyformViewer.state().rendered")
    page.page.wait_for_timeout(2000)
    fps = (page.page.evaluate("window.skyformViewer.state().rendered") - r0) / 2
    print(f"swarm-1000 replay: {fps:.1f} frames/s while playing")
    page.page.click("#play")
    page.slide_to(0)
    before = page.canvas_pixels()
    page.slide_to(5)
    after = page.canvas_pixels()
    changed = int((np.abs(after - before).max(axis=2) > 40).sum())
    assert changed > 1000, f"only {changed} pixels changed in 5 s of a 1 000-agent swarm"
    assert page.errors == [], page.errors
    assert page.external_requests() == [], page.external_requests()


def test_a_10000_agent_run_opens(browser, tmp_path):
    import numpy as np

    # swarm-1000's obstacles with a 40 × 10 × 25 lattice (10 000 agents, clear of the
    # spheres), 0.5 s of flight: 2 frames, to keep CI time down
    out = tmp_path / "swarm10k"
    skyform(
        "run", "scenarios/swarm-1000.toml",
        "--set", "formation.lattice.count=[40,10,25]",
        "--set", "simulation.duration=0.5",
        "--out", str(out), "--replay", "--quiet",
    )
    html = out / "replay.html"
    assert html.stat().st_size <= BUDGET_BYTES
    page = Page(browser, html)
    seconds = page.open(timeout_s=SWARM_OPEN_SECONDS * 2)
    print(f"10 000-agent replay: {html.stat().st_size} bytes, first frames after {seconds:.1f} s")
    assert page.page.evaluate("window.skyformViewer.agents") == 10_000
    page.page.click("#play")
    page.slide_to(0.5)
    pixels = page.canvas_pixels()
    colours = len(np.unique(pixels.reshape(-1, 3), axis=0))
    assert colours > 200, f"canvas has only {colours} colours"
    # a pick among 10 000 instanced agents
    p = page.page.evaluate("window.skyformViewer.screenPosition(9999)")
    page.page.mouse.click(p["x"], p["y"])
    assert page.page.inner_text("#pick-id").startswith("agent ")
    assert page.errors == [], page.errors
    assert page.external_requests() == [], page.external_requests()


def test_the_replay_has_a_scale_airframes_to_scale_and_every_agent_in_view(browser, detour):
    summary = json.loads((detour / "summary.json").read_text())
    arm = summary["parameters"]["vehicle"]["arm"]
    page = Page(browser, detour / "replay.html", "#paused")
    page.open(timeout_s=60)
    v = "window.skyformViewer"
    assert page.page.evaluate(f"{v}.state().playing") is False
    # the airframe drawn at its size: rotor centre to rotor centre = 2 × vehicle.arm
    assert page.page.evaluate(f"{v}.span") == pytest.approx(2 * arm)
    for i in range(3):
        assert page.page.evaluate(f"{v}.drawnSpan({i})") == pytest.approx(2 * arm, rel=1e-6)
    assert f"drawn to scale: {2 * arm:.4f} m" in page.page.inner_text("#note")
    # the scale bar: its drawn width in CSS px times metres per px is the length it reads
    text = page.page.evaluate(f"{v}.scaleText()")
    metres = float(text.split()[0])
    assert text.endswith(" m") and metres > 0
    s = page.page.evaluate(f"{v}.scale()")
    width = page.page.eval_on_selector("#scale-bar", "el => el.getBoundingClientRect().width")
    # the bar's border adds 4 px to its content width
    assert abs((width - 4) * s["perPx"] - metres) <= 0.02 * metres, (width, s, metres)
    assert 1280 / 16 <= width <= 1280 / 3
    # every agent stays inside the picture all run long (the camera fits all trajectories)
    t_end = page.page.evaluate(f"{v}.tEnd")
    outside = []
    for k in range(0, 41):
        t = t_end * k / 40
        page.page.evaluate(f"{v}.seek({t})")
        for i in range(3):
            p = page.page.evaluate(f"{v}.screenPosition({i})")
            if p is None or not (0 <= p["x"] <= 1280 and 0 <= p["y"] <= 800):
                outside.append((t, i, p))
    assert outside == [], outside
    assert page.errors == [], page.errors


def test_the_page_goes_idle_when_paused_and_a_headless_screenshot_finishes(browser, detour, tmp_path):
    page = Page(browser, detour / "replay.html")
    page.open(timeout_s=60)
    v = "window.skyformViewer"
    assert page.page.evaluate(f"{v}.state().looping") is True  # playing: frames requested
    page.page.click("#play")
    page.page.wait_for_timeout(300)
    state = page.page.evaluate(f"{v}.state()")
    assert state["playing"] is False and state["looping"] is False, state
    rendered = state["rendered"]
    page.page.wait_for_timeout(500)
    assert page.page.evaluate(f"{v}.state().rendered") == rendered  # nothing drawn while idle
    # a camera move wakes it for one frame, then it is idle again
    page.page.mouse.move(640, 400)
    page.page.mouse.wheel(0, -200)
    page.page.wait_for_timeout(300)
    state = page.page.evaluate(f"{v}.state()")
    assert state["rendered"] > rendered and state["looping"] is False, state
    assert page.errors == [], page.errors

    # Chromium's own headless screenshot ends once the page is idle: with the replay
    # opened at a time (#t=…, paused) and with it playing to its end
    require(CHROMIUM.is_file(), f"{CHROMIUM} is missing (apt-get install chromium)")
    url = (detour / "replay.html").resolve().as_uri()
    for fragment, budget in (("#t=120", 5000), ("", 60000)):
        shot = tmp_path / f"shot{len(fragment)}.png"
        r = subprocess.run(
            [str(CHROMIUM), "--headless", *FLAGS, f"--user-data-dir={tmp_path / 'profile'}",
             "--window-size=1280,800", f"--virtual-time-budget={budget}",
             f"--screenshot={shot}", url + fragment],
            capture_output=True, text=True, timeout=300,
        )
        assert r.returncode == 0, r.stderr[-2000:]
        assert shot.is_file() and shot.stat().st_size > 10_000, r.stderr[-2000:]
