// Entry point of the replay page: decode the inlined run, build the scene, run the loop.
import { decode } from './data.js';
import { Viewer } from './scene.js';
import { Ui } from './ui.js';

function start() {
  const d = decode(JSON.parse(document.getElementById('skyform-data').textContent));
  const viewer = new Viewer(document.getElementById('view'), d);
  const ui = new Ui(viewer, d);
  // The loop runs only while something moves: while playing, or for one frame after a
  // change (camera, seek, resize). Paused or past the end the page is idle (no
  // requestAnimationFrame pending), so a headless `--virtual-time-budget` screenshot ends.
  let last = performance.now();
  let frames = 0;
  let pending = false;
  const loop = (now) => {
    pending = false;
    ui.tick(Math.min(Math.max(now - last, 0) / 1000, 1)); // at most 1 s per frame (after a hidden tab)
    last = now;
    if (viewer.dirty) {
      viewer.render();
      frames++;
    }
    if (ui.playing || viewer.dirty) schedule();
  };
  const schedule = () => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(loop);
  };
  const wake = () => {
    if (!pending) last = performance.now();
    schedule();
  };
  viewer.onDirty = wake;
  viewer.onRender = () => ui.showScale();
  ui.wake = wake;
  viewer.render();
  frames++;
  const paused = /(^|[#&])paused\b/.test(location.hash);
  const at = /(?:^|[#&])t=([0-9.eE+-]+)/.exec(location.hash);
  if (at) ui.seek(Number(at[1]));
  if (paused || at) ui.setPlaying(false);
  viewer.dirty = true; // one frame from the loop (with the scale bar), then idle if paused
  // For scripted use (the browser test): positions on screen, seeking, state.
  window.skyformViewer = {
    agents: d.n,
    frames: d.K,
    tEnd: ui.t1,
    screenPosition: (i) => viewer.screenPosition(i),
    seek: (t) => { ui.setPlaying(false); ui.seek(t); viewer.render(); },
    pick: (i) => ui.pick(i),
    state: () => ({ time: viewer.time, playing: ui.playing, picked: ui.picked, follow: viewer.follow, rendered: frames, looping: pending }),
    span: viewer.span,
    // drawn size of agent i: the distance between its rotor centres across (m)
    drawnSpan: (i) => {
      const a = viewer.agents.instanceMatrix.array;
      return Math.hypot(a[i * 16], a[i * 16 + 1], a[i * 16 + 2]);
    },
    scale: () => viewer.scale(),
    scaleText: () => document.getElementById('scale-text').textContent,
  };
}

try {
  start();
} catch (e) {
  const box = document.getElementById('fatal');
  box.hidden = false;
  box.textContent = `The replay cannot be shown: ${e && e.message ? e.message : e}`;
  throw e;
}
