// Controls: play/pause, speed, time slider, frame stepping, picking, follow, the
// tracking-error plot of the picked agent.
import { errorSeries, locate, sample } from './data.js';
import { ALL_PATHS_MAX } from './scene.js';

const $ = (id) => document.getElementById(id);
const NICE_SPEEDS = [0.1, 0.2, 0.5, 1, 2, 5, 10, 20, 50, 100];

function fmt(x, unit) {
  if (!Number.isFinite(x)) return '—';
  const a = Math.abs(x);
  const s = a >= 100 ? x.toFixed(1) : a >= 1 ? x.toFixed(2) : a >= 0.01 ? x.toFixed(4) : x.toExponential(2);
  return `${s} ${unit}`;
}

export class Ui {
  constructor(viewer, d) {
    this.v = viewer;
    this.d = d;
    this.t0 = d.t[0];
    this.t1 = d.t[d.K - 1];
    this.playing = true;
    this.picked = -1;
    this.series = null;
    this.lastFrame = null;
    this.wake = () => {}; // set by main.js: restarts the animation loop

    $('title').textContent = `${d.scenario}${d.variant && d.variant !== 'default' ? ' / ' + d.variant : ''}`;
    const status = d.status === 'diverged' && d.divergence
      ? `diverged: agent ${d.divergence.agent} at t = ${Number(d.divergence.t).toFixed(3)} s (${d.divergence.quantity})`
      : d.status;
    $('status').textContent = `${d.n} agent${d.n === 1 ? '' : 's'} · ${d.obstacles.length} obstacle${d.obstacles.length === 1 ? '' : 's'} · ${status}`;
    $('status').className = d.status === 'diverged' ? 'bad' : '';
    const notes = [d.note];
    notes.push(viewer.span
      ? `Quadrotors drawn to scale: ${fmt(viewer.span, 'm')} rotor centre to rotor centre (2 × vehicle.arm); a dot marks each at any zoom.`
      : `Quadrotors drawn ${fmt(viewer.size, 'm')} across (the run does not give vehicle.arm).`);
    notes.push(`Grid cells ${fmt(viewer.cell, 'm')}; axes x red, y green, z blue.`);
    if (d.n > ALL_PATHS_MAX) notes.push(`Paths: leader and picked agent only (more than ${ALL_PATHS_MAX} agents).`);
    if (d.n > 64) notes.push('Formation links not drawn (more than 64 agents).');
    $('note').textContent = notes.join(' ');
    if (d.n > ALL_PATHS_MAX) $('allpaths-row').hidden = false;
    // legend rows of what this run does not have
    const absent = {
      followers: d.n < 2,
      'vf-obstacle': !d.vf.some((v) => v.kind === 'obstacle'),
      'vf-inter': !d.vf.some((v) => v.kind === 'inter-agent'),
      links: !viewer.links,
      obstacles: d.obstacles.length === 0,
    };
    for (const el of document.querySelectorAll('[data-row]')) el.hidden = absent[el.dataset.row];

    const slider = $('time');
    slider.min = String(this.t0);
    slider.max = String(this.t1);
    slider.step = 'any';
    slider.addEventListener('input', () => this.seek(Number(slider.value)));
    $('play').addEventListener('click', (e) => {
      this.setPlaying(!this.playing);
      e.currentTarget.blur(); // Space is ours, not a second click of a focused button
    });
    const speed = $('speed');
    const want = (this.t1 - this.t0) / 20;
    const def = NICE_SPEEDS.reduce((b, s) => (Math.abs(Math.log(s / want)) < Math.abs(Math.log(b / want)) ? s : b), 1);
    speed.value = String(Math.log10(def));
    speed.addEventListener('input', () => this.showSpeed());
    this.showSpeed();
    $('allpaths').addEventListener('change', (e) => viewer.setAllFlown(e.target.checked));
    $('follow').addEventListener('click', () => this.setFollow(viewer.follow === this.picked ? -1 : this.picked));
    $('unpick').addEventListener('click', () => this.pick(-1));
    $('plot').addEventListener('click', (e) => {
      const r = e.target.getBoundingClientRect();
      this.seek(this.t0 + ((e.clientX - r.left - 34) / (r.width - 40)) * (this.t1 - this.t0));
    });

    const canvas = viewer.renderer.domElement;
    let down = null;
    canvas.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
    canvas.addEventListener('pointerup', (e) => {
      if (!down || Math.hypot(e.clientX - down[0], e.clientY - down[1]) > 4) return;
      down = null;
      this.pick(viewer.pickAt(e.clientX, e.clientY));
    });
    window.addEventListener('keydown', (e) => this.key(e));
    this.seek(this.t0);
  }

  key(e) {
    if (e.key === ' ') this.setPlaying(!this.playing);
    else if (e.key === 'ArrowRight') this.step(1);
    else if (e.key === 'ArrowLeft') this.step(-1);
    else if (e.key === 'Home') this.seek(this.t0);
    else if (e.key === 'End') this.seek(this.t1);
    else if (e.key === 'f' || e.key === 'F') this.setFollow(this.v.follow >= 0 ? -1 : this.picked);
    else if (e.key === 'Escape') { this.setFollow(-1); this.pick(-1); } else return;
    e.preventDefault();
  }

  speed() {
    return 10 ** Number($('speed').value);
  }

  showSpeed() {
    const s = this.speed();
    $('speed-value').textContent = `${s < 1 ? s.toFixed(2) : s < 10 ? s.toFixed(1) : s.toFixed(0)}×`;
  }

  setPlaying(on) {
    if (on && this.v.time >= this.t1) this.seek(this.t0);
    this.playing = on;
    $('play').textContent = on ? '❚❚' : '▶';
    $('play').title = on ? 'pause (space)' : 'play (space)';
    if (on) this.wake();
  }

  // The scale bar: its length on screen and in metres at the orbit target's distance.
  showScale() {
    const s = this.v.scale();
    $('scale-bar').style.width = `${s.pixels.toFixed(1)}px`;
    $('scale-text').textContent = `${s.metres >= 1 ? s.metres : s.metres.toPrecision(1)} m`;
  }

  // One recorded frame forwards or backwards (pauses).
  step(dir) {
    this.setPlaying(false);
    const { k, f } = locate(this.d, this.v.time);
    const next = dir > 0 ? Math.min(k + 1, this.d.K - 1) : f > 0 ? k : Math.max(k - 1, 0);
    this.seek(this.d.t[next]);
  }

  seek(t) {
    this.v.setTime(t);
    this.refresh();
  }

  setFollow(i) {
    this.v.follow = i;
    $('follow').textContent = i >= 0 && i === this.picked ? 'stop following' : 'follow';
    if (i >= 0) this.v.setTime(this.v.time);
  }

  pick(i) {
    const v = this.v;
    if (this.picked >= 0 && this.picked !== 0 && this.d.n > ALL_PATHS_MAX) v.hidePaths(this.picked);
    if (v.follow >= 0 && v.follow !== i) this.setFollow(-1);
    this.picked = i;
    $('pick').hidden = i < 0;
    if (i >= 0) {
      v.showPaths(i);
      this.series = errorSeries(this.d, i);
      $('pick-id').textContent = `agent ${i}${i === 0 ? ' (leader)' : ''}`;
      $('follow').textContent = 'follow';
    }
    this.refresh();
  }

  // Text and plot of the picked agent at the current time.
  refresh() {
    const d = this.d;
    const t = this.v.time;
    $('time').value = String(t);
    $('time-value').textContent = `t = ${t.toFixed(2)} s / ${this.t1.toFixed(1)} s`;
    const i = this.picked;
    if (i < 0) return;
    const { k, f } = locate(d, t);
    const p = sample(d, d.p, k, f, i, new Float64Array(3));
    const xd = sample(d, d.xd, k, f, i, new Float64Array(3));
    const err = Math.hypot(p[0] - xd[0], p[1] - xd[1], p[2] - xd[2]);
    let obs = Infinity;
    let obsK = -1;
    d.obstacles.forEach((o, j) => {
      const s = Math.hypot(p[0] - o.center[0], p[1] - o.center[1], p[2] - o.center[2]) - o.radius;
      if (s < obs) { obs = s; obsK = j; }
    });
    let nb = Infinity;
    let nbJ = -1;
    const cur = this.v.cur;
    for (let j = 0; j < d.n; j++) {
      if (j === i) continue;
      const s = Math.hypot(cur[j * 3] - cur[i * 3], cur[j * 3 + 1] - cur[i * 3 + 1], cur[j * 3 + 2] - cur[i * 3 + 2]);
      if (s < nb) { nb = s; nbJ = j; }
    }
    const kind = this.v.activeKind[i];
    $('pick-err').textContent = fmt(err, 'm');
    $('pick-obs').textContent = obsK < 0 ? 'no obstacles' : `${fmt(obs, 'm')} (surface of #${obsK})`;
    $('pick-nb').textContent = nbJ < 0 ? 'alone' : `${fmt(nb, 'm')} (agent ${nbJ})`;
    $('pick-vf').textContent = kind === 2 ? 'obstacle: active' : kind === 1 ? 'inter-agent: active' : 'inactive';
    $('pick-vf').className = kind ? 'vf-on' : '';
    this.plot();
  }

  // |E|(t) of the picked agent, log scale, with a cursor at the current time.
  plot() {
    const c = $('plot');
    const dpr = window.devicePixelRatio || 1;
    const W = c.clientWidth;
    const H = c.clientHeight;
    if (c.width !== W * dpr) { c.width = W * dpr; c.height = H * dpr; }
    const g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, W, H);
    const e = this.series;
    let hi = -Infinity;
    for (const x of e) if (x > 0 && Number.isFinite(x)) hi = Math.max(hi, x);
    if (!Number.isFinite(hi)) hi = 1;
    const top = Math.ceil(Math.log10(hi));
    const bottom = Math.min(top - 1, Math.max(top - 6, -6));
    const L = 34;
    const R = W - 6;
    const T = 6;
    const B = H - 16;
    const xs = (t) => L + ((t - this.t0) / (this.t1 - this.t0 || 1)) * (R - L);
    const ys = (v) => T + ((top - Math.log10(Math.max(v, 10 ** bottom))) / (top - bottom)) * (B - T);
    g.font = '10px sans-serif';
    g.fillStyle = '#8893a5';
    g.strokeStyle = '#2c3444';
    g.lineWidth = 1;
    const every = (B - T) / (top - bottom) < 14 ? 2 : 1;
    for (let dec = bottom; dec <= top; dec++) {
      const y = ys(10 ** dec);
      g.beginPath(); g.moveTo(L, y); g.lineTo(R, y); g.stroke();
      if ((top - dec) % every === 0) g.fillText(`1e${dec}`, 2, y + 3);
    }
    g.fillText(`${this.t0.toFixed(0)} s`, L, H - 3);
    g.fillText(`${this.t1.toFixed(0)} s`, R - 30, H - 3);
    g.fillText('|E| (m)', L + 40, H - 3);
    g.strokeStyle = '#5fb8ff';
    g.beginPath();
    for (let k = 0; k < this.d.K; k++) {
      const x = xs(this.d.t[k]);
      const y = ys(e[k]);
      if (k === 0) g.moveTo(x, y); else g.lineTo(x, y);
    }
    g.stroke();
    g.strokeStyle = '#ffc23d';
    const x = xs(this.v.time);
    g.beginPath(); g.moveTo(x, T); g.lineTo(x, B); g.stroke();
  }

  // Advances playback by `dt` seconds of wall time.
  tick(dt) {
    if (this.playing) {
      const t = this.v.time + dt * this.speed();
      if (t >= this.t1) {
        this.seek(this.t1);
        this.setPlaying(false);
      } else this.seek(t);
    }
  }
}
