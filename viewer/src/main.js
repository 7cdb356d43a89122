// Entry point of the replay page: decode the inlined run, build the scene, run the loop.
import { decode } from './data.js';
import { Viewer } from './scene.js';
import { Ui } from './ui.js';

function start() {
  const d = decode(JSON.parse(document.getElementById('skyform-data').textContent));
  const viewer = new Viewer(document.getElementById('view'), d);
  const ui = new Ui(viewer, d);
  let last = performance.now();
  let frames = 0;
  const loop = (now) => {
    ui.tick(Math.min((now - last) / 1000, 1)); // at most 1 s per frame (after a hidden tab)
    last = now;
    if (viewer.dirty) {
      viewer.render();
      frames++;
    }
    requestAnimationFrame(loop);
  };
  viewer.render();
  frames++;
  requestAnimationFrame(loop);
  // For scripted use (the browser test): positions on screen, seeking, state.
  window.skyformViewer = {
    agents: d.n,
    frames: d.K,
    tEnd: ui.t1,
    screenPosition: (i) => viewer.screenPosition(i),
    seek: (t) => { ui.setPlaying(false); ui.seek(t); viewer.render(); },
    pick: (i) => ui.pick(i),
    state: () => ({ time: viewer.time, playing: ui.playing, picked: ui.picked, follow: viewer.follow, rendered: frames }),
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
