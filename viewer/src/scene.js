// The 3-D scene: obstacles, paths, instanced quadrotors, virtual-force marks, formation
// links. World frame z up, as in skyform.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';
import { mergeGeometries } from 'three/examples/jsm/utils/BufferGeometryUtils.js';
import { locate, sample } from './data.js';

export const COLORS = {
  background: 0x11161f,
  leader: 0xffc23d,
  follower: 0x5fb8ff,
  planned: 0xffffff,
  reference: 0x9aa4b2,
  obstacle: 0x7a8fa8,
  vfObstacle: 0xff4d4d,
  vfInter: 0xd36bff,
  link: 0x46d18c,
};
/** Above this many agents only the leader's and the picked agent's paths are drawn. */
export const ALL_PATHS_MAX = 50;
/** Above this many agents: no antialiasing, pixel ratio 1, coarse rotors (software WebGL). */
export const SWARM = 200;
/** Above this many agents the leader-follower links are not drawn. */
export const LINKS_MAX = 64;

/** A nice length for a scale: 1, 2 or 5 × 10^k, the largest at most `x`. */
export function niceLength(x) {
  const p = 10 ** Math.floor(Math.log10(x));
  for (const m of [5, 2, 1]) if (m * p <= x) return m * p;
  return p;
}

function quadrotorGeometry(segments, rotor) {
  // span 1 (rotor centre to rotor centre across: 2 × vehicle.arm), nose along body +x;
  // rotor: propeller radius over the span
  const parts = [];
  for (const angle of [Math.PI / 4, -Math.PI / 4]) {
    const arm = new THREE.BoxGeometry(1, 0.07, 0.04);
    arm.rotateZ(angle);
    parts.push(arm);
  }
  parts.push(new THREE.BoxGeometry(0.26, 0.2, 0.1));
  const nose = new THREE.BoxGeometry(0.22, 0.07, 0.07);
  nose.translate(0.2, 0, 0.03);
  parts.push(nose);
  const r = 0.5 / Math.SQRT2;
  for (const [sx, sy] of [[1, 1], [1, -1], [-1, 1], [-1, -1]]) {
    const disc = new THREE.CylinderGeometry(rotor, rotor, 0.02, segments);
    disc.rotateX(Math.PI / 2);
    disc.translate(sx * r, sy * r, 0.04);
    parts.push(disc);
  }
  return mergeGeometries(parts.map((g) => g.toNonIndexed()));
}

function bounds(d) {
  const box = new THREE.Box3();
  const v = new THREE.Vector3();
  for (const arr of [d.p, d.xr]) {
    for (let j = 0; j < arr.length; j += 3) box.expandByPoint(v.set(arr[j], arr[j + 1], arr[j + 2]));
  }
  for (const o of d.obstacles) {
    box.expandByPoint(v.set(o.center[0] - o.radius, o.center[1] - o.radius, o.center[2] - o.radius));
    box.expandByPoint(v.set(o.center[0] + o.radius, o.center[1] + o.radius, o.center[2] + o.radius));
  }
  return box;
}

function polyline(d, arr, i, color, dash) {
  const pts = new Float32Array(d.K * 3);
  for (let k = 0; k < d.K; k++) {
    const a = (k * d.n + i) * 3;
    pts[k * 3] = arr[a];
    pts[k * 3 + 1] = arr[a + 1];
    pts[k * 3 + 2] = arr[a + 2];
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.BufferAttribute(pts, 3));
  const m = dash
    ? new THREE.LineDashedMaterial({ color, dashSize: dash[0], gapSize: dash[1], transparent: true, opacity: dash[2] })
    : new THREE.LineBasicMaterial({ color });
  const line = new THREE.Line(g, m);
  if (dash) line.computeLineDistances();
  return line;
}

export class Viewer {
  constructor(container, d) {
    this.d = d;
    this.container = container;
    const swarm = d.n > SWARM;
    this.renderer = new THREE.WebGLRenderer({ antialias: !swarm });
    this.renderer.setPixelRatio(swarm ? 1 : Math.min(window.devicePixelRatio || 1, 2));
    this.dirty = true; // render only when something changed
    container.appendChild(this.renderer.domElement);
    this.scene = new THREE.Scene();
    this.scene.background = new THREE.Color(COLORS.background);

    this.box = bounds(d);
    const box = this.box;
    this.center = box.getCenter(new THREE.Vector3());
    this.extent = Math.max(box.getSize(new THREE.Vector3()).length(), 1);
    // drawn to scale: rotor centre to rotor centre across = 2 × vehicle.arm (page data)
    this.span = d.vehicle && d.vehicle.span > 0 ? d.vehicle.span : 0;
    this.size = this.span || this.extent / 40;
    this.rotor = d.vehicle && d.vehicle.span > 0 ? Math.min(d.vehicle.propeller_radius / d.vehicle.span, 0.35) : 0.17;

    this.camera = new THREE.PerspectiveCamera(45, 1, Math.min(this.extent / 5000, this.size / 20), this.extent * 20);
    this.camera.up.set(0, 0, 1);
    this.view = new THREE.Vector3(1.0, -1.3, 0.75).normalize();
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.moved = false; // the user moved the camera: a resize no longer refits it
    this.controls.addEventListener('start', () => { this.moved = true; });
    this.controls.addEventListener('change', () => { this.dirty = true; });
    this.onDirty = null;

    this.scene.add(new THREE.HemisphereLight(0xdde8ff, 0x303540, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(0.4, -0.6, 1);
    this.scene.add(sun);

    this.addGround(box);
    this.addObstacles();
    this.addAgents();
    this.addVirtualForces();
    this.addLinks();
    this.paths = new THREE.Group();
    this.scene.add(this.paths);
    this.allFlown = null;
    this.pathGroups = new Map();
    if (d.n <= ALL_PATHS_MAX) for (let i = 0; i < d.n; i++) this.showPaths(i);
    else this.showPaths(0);

    this.cur = new Float32Array(d.n * 3);
    this.time = d.t[0];
    this.follow = -1;
    this.resize();
    window.addEventListener('resize', () => this.resize());
  }

  get dirty() { return this._dirty; }

  set dirty(v) {
    this._dirty = v;
    if (v && this.onDirty) this.onDirty();
  }

  // Camera along `this.view` at the distance where every corner of the box of all
  // trajectories and obstacles is inside the picture (5 % margin on each side).
  fit() {
    const cam = this.camera;
    const tanV = Math.tan((cam.fov * Math.PI) / 360) * 0.9;
    const tanH = tanV * cam.aspect;
    const f = this.view.clone().negate();
    const right = new THREE.Vector3().crossVectors(f, cam.up).normalize();
    const up = new THREE.Vector3().crossVectors(right, f);
    const b = this.box;
    const o = new THREE.Vector3();
    let dist = 0;
    for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y]) for (const z of [b.min.z, b.max.z]) {
      o.set(x, y, z).sub(this.center);
      const along = o.dot(this.view);
      dist = Math.max(dist, along + Math.abs(o.dot(right)) / tanH, along + Math.abs(o.dot(up)) / tanV);
    }
    cam.position.copy(this.center).addScaledVector(this.view, Math.max(dist, this.size * 4));
    this.controls.target.copy(this.center);
    this.controls.update();
    this.dirty = true;
  }

  // The scale bar: a nice length about 1/8 of the picture's width at the orbit target.
  scale() {
    const cam = this.camera;
    const h = this.renderer.domElement.clientHeight || 1;
    const dist = cam.position.distanceTo(this.controls.target);
    const perPx = (2 * dist * Math.tan((cam.fov * Math.PI) / 360)) / h; // m per CSS px
    const w = this.renderer.domElement.clientWidth || 1;
    const len = niceLength((w / 8) * perPx);
    return { metres: len, pixels: len / perPx, perPx };
  }

  addGround(box) {
    // square cells of a nice length (the legend names it), about 20 across
    const wide = Math.max(box.max.x - box.min.x, box.max.y - box.min.y) * 1.2 || 10;
    this.cell = niceLength(wide / 16);
    const cells = Math.ceil(wide / this.cell);
    const grid = new THREE.GridHelper(cells * this.cell, cells, 0x3a4456, 0x262d3a);
    grid.rotateX(Math.PI / 2);
    grid.position.set(this.center.x, this.center.y, Math.min(box.min.z, 0));
    this.scene.add(grid);
    const axes = new THREE.AxesHelper(this.cell); // x red, y green, z blue, one cell long
    axes.position.copy(grid.position);
    this.scene.add(axes);
  }

  addObstacles() {
    const obs = this.d.obstacles;
    if (obs.length === 0) return;
    const m = new THREE.Matrix4();
    const sphere = new THREE.InstancedMesh(
      new THREE.SphereGeometry(1, 48, 24),
      new THREE.MeshLambertMaterial({ color: COLORS.obstacle, transparent: true, opacity: 0.38, depthWrite: false }),
      obs.length,
    );
    obs.forEach((o, k) => sphere.setMatrixAt(k, m.makeScale(o.radius, o.radius, o.radius).setPosition(...o.center)));
    sphere.renderOrder = 2;
    this.scene.add(sphere);
    if (this.d.range) {
      // the repulsion shell: obstacle radius + planner range
      const shell = new THREE.InstancedMesh(
        new THREE.SphereGeometry(1, 24, 12),
        new THREE.MeshBasicMaterial({ color: COLORS.obstacle, wireframe: true, transparent: true, opacity: 0.07, depthWrite: false }),
        obs.length,
      );
      obs.forEach((o, k) => {
        const r = o.radius + this.d.range;
        shell.setMatrixAt(k, m.makeScale(r, r, r).setPosition(...o.center));
      });
      shell.renderOrder = 3;
      this.scene.add(shell);
    }
  }

  addAgents() {
    const d = this.d;
    this.agents = new THREE.InstancedMesh(quadrotorGeometry(d.n > SWARM ? 6 : 20, this.rotor), new THREE.MeshLambertMaterial(), d.n);
    this.agents.instanceMatrix.setUsage(THREE.DynamicDrawUsage);
    this.baseColor = [];
    const c = new THREE.Color();
    for (let i = 0; i < d.n; i++) {
      c.setHex(i === 0 ? COLORS.leader : COLORS.follower);
      // followers: blues to teals (violet and red mean a virtual force)
      if (i > 0 && d.n <= ALL_PATHS_MAX) c.offsetHSL((((i - 1) * 0.37) % 0.16) - 0.1, 0, ((i % 3) - 1) * 0.08);
      this.baseColor.push(c.getHex());
      this.agents.setColorAt(i, c);
    }
    this.agents.frustumCulled = false;
    this.scene.add(this.agents);
    // a dot of fixed screen size on each agent: visible at any zoom (the airframe itself
    // is drawn to scale, a fraction of a metre)
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array(d.n * 3), 3));
    const cols = new Float32Array(d.n * 3);
    for (let i = 0; i < d.n; i++) c.setHex(this.baseColor[i]).toArray(cols, i * 3);
    g.setAttribute('color', new THREE.BufferAttribute(cols, 3));
    this.dots = new THREE.Points(g, new THREE.PointsMaterial({ size: d.n > SWARM ? 4 : 8, sizeAttenuation: false, vertexColors: true }));
    this.dots.frustumCulled = false;
    this.scene.add(this.dots);
    this.activeKind = new Uint8Array(d.n); // 0 none, 1 inter-agent, 2 obstacle
    this.halo = new THREE.InstancedMesh(
      new THREE.SphereGeometry(1, 20, 10),
      new THREE.MeshBasicMaterial({ transparent: true, opacity: 0.35, depthWrite: false }),
      d.n,
    );
    this.halo.count = 0;
    this.halo.frustumCulled = false;
    this.scene.add(this.halo);
  }

  // Activations: a dot where each starts, the flown path while it lasts in its colour.
  addVirtualForces() {
    const d = this.d;
    if (d.vf.length === 0) return;
    const dots = [];
    const dotColors = [];
    const seg = [];
    const segColors = [];
    const c = new THREE.Color();
    const a = new Float32Array(3);
    const b = new Float32Array(3);
    for (const v of d.vf) {
      c.setHex(v.kind === 'obstacle' ? COLORS.vfObstacle : COLORS.vfInter);
      const s = locate(d, v.start);
      sample(d, d.p, s.k, s.f, v.agent, a);
      dots.push(a[0], a[1], a[2]);
      dotColors.push(c.r, c.g, c.b);
      let prev = Float32Array.from(a);
      const e = locate(d, v.end);
      for (let k = s.k + 1; k <= e.k + 1 && k < d.K; k++) {
        if (k === e.k + 1) sample(d, d.p, e.k, e.f, v.agent, b);
        else sample(d, d.p, k, 0, v.agent, b);
        seg.push(prev[0], prev[1], prev[2], b[0], b[1], b[2]);
        segColors.push(c.r, c.g, c.b, c.r, c.g, c.b);
        prev = Float32Array.from(b);
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(dots, 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute(dotColors, 3));
    this.scene.add(new THREE.Points(g, new THREE.PointsMaterial({ size: 6, sizeAttenuation: false, vertexColors: true })));
    if (seg.length) {
      const sg = new THREE.BufferGeometry();
      sg.setAttribute('position', new THREE.Float32BufferAttribute(seg, 3));
      sg.setAttribute('color', new THREE.Float32BufferAttribute(segColors, 3));
      const lines = new THREE.LineSegments(sg, new THREE.LineBasicMaterial({ vertexColors: true }));
      lines.renderOrder = 1;
      this.scene.add(lines);
    }
  }

  addLinks() {
    const n = this.d.n;
    this.links = null;
    if (n < 2 || n > LINKS_MAX) return;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(new Float32Array((n - 1) * 6), 3));
    this.links = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: COLORS.link, transparent: true, opacity: 0.7 }));
    this.links.frustumCulled = false;
    this.scene.add(this.links);
  }

  // The three paths of agent i: flown (solid), planned (dashed), reference (dotted).
  showPaths(i) {
    if (this.pathGroups.has(i)) return;
    const d = this.d;
    const e = this.extent;
    const group = new THREE.Group();
    group.add(polyline(d, d.xr, i, COLORS.reference, [e / 400, e / 250, 0.8]));
    group.add(polyline(d, d.xd, i, COLORS.planned, [e / 80, e / 160, 0.7]));
    group.add(polyline(d, d.p, i, this.baseColor[i]));
    this.pathGroups.set(i, group);
    this.paths.add(group);
    this.dirty = true;
  }

  hidePaths(i) {
    const g = this.pathGroups.get(i);
    if (!g) return;
    this.paths.remove(g);
    g.traverse((o) => {
      if (o.geometry) o.geometry.dispose();
      if (o.material) o.material.dispose();
    });
    this.pathGroups.delete(i);
    this.dirty = true;
  }

  // Swarms: every flown path at once, faint (one draw call).
  setAllFlown(on) {
    const d = this.d;
    this.dirty = true;
    if (!on) {
      if (this.allFlown) {
        this.scene.remove(this.allFlown);
        this.allFlown.geometry.dispose();
        this.allFlown = null;
      }
      return;
    }
    if (this.allFlown || d.K < 2) return;
    const pos = new Float32Array(d.n * (d.K - 1) * 6);
    let o = 0;
    for (let i = 0; i < d.n; i++) {
      for (let k = 0; k + 1 < d.K; k++) {
        const a = (k * d.n + i) * 3;
        const b = a + d.n * 3;
        pos.set([d.p[a], d.p[a + 1], d.p[a + 2], d.p[b], d.p[b + 1], d.p[b + 2]], o);
        o += 6;
      }
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    this.allFlown = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: COLORS.follower, transparent: true, opacity: 0.25 }));
    this.scene.add(this.allFlown);
  }

  resize() {
    const w = this.container.clientWidth || window.innerWidth;
    const h = this.container.clientHeight || window.innerHeight;
    this.renderer.setSize(w, h);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    if (!this.moved) this.fit();
    this.dirty = true;
  }

  // Places everything at `time`.
  setTime(time) {
    const d = this.d;
    this.dirty = true;
    this.time = Math.min(Math.max(time, d.t[0]), d.t[d.K - 1]);
    const { k, f } = locate(d, this.time);
    const att = new Float32Array(3);
    const m = new THREE.Matrix4();
    const q = new THREE.Quaternion();
    const e = new THREE.Euler(0, 0, 0, 'ZYX'); // R = Rz(yaw) Ry(pitch) Rx(roll)
    const pos = new THREE.Vector3();
    const scl = new THREE.Vector3();
    for (let i = 0; i < d.n; i++) {
      sample(d, d.p, k, f, i, this.cur, i * 3);
      sample(d, d.att, k, f, i, att);
      e.set(att[0], att[1], att[2], 'ZYX');
      q.setFromEuler(e);
      const s = this.size;
      m.compose(pos.fromArray(this.cur, i * 3), q, scl.set(s, s, s));
      this.agents.setMatrixAt(i, m);
    }
    this.agents.instanceMatrix.needsUpdate = true;
    this.dots.geometry.attributes.position.array.set(this.cur);
    this.dots.geometry.attributes.position.needsUpdate = true;
    this.updateVirtualForces();
    if (this.links) {
      const arr = this.links.geometry.attributes.position.array;
      for (let i = 1; i < d.n; i++) {
        arr.set(this.cur.subarray(0, 3), (i - 1) * 6);
        arr.set(this.cur.subarray(i * 3, i * 3 + 3), (i - 1) * 6 + 3);
      }
      this.links.geometry.attributes.position.needsUpdate = true;
    }
    if (this.follow >= 0) {
      const target = pos.fromArray(this.cur, this.follow * 3);
      const delta = target.clone().sub(this.controls.target);
      this.camera.position.add(delta);
      this.controls.target.copy(target);
    }
  }

  updateVirtualForces() {
    const d = this.d;
    const kind = new Uint8Array(d.n);
    for (const v of d.vf) {
      if (v.start > this.time) break;
      if (v.end >= this.time) kind[v.agent] = Math.max(kind[v.agent], v.kind === 'obstacle' ? 2 : 1);
    }
    const c = new THREE.Color();
    const m = new THREE.Matrix4();
    let changed = false;
    let h = 0;
    for (let i = 0; i < d.n; i++) {
      if (kind[i] !== this.activeKind[i]) {
        c.setHex(kind[i] === 2 ? COLORS.vfObstacle : kind[i] === 1 ? COLORS.vfInter : this.baseColor[i]);
        this.agents.setColorAt(i, c);
        c.toArray(this.dots.geometry.attributes.color.array, i * 3);
        changed = true;
      }
      if (kind[i]) {
        const r = this.size * 1.1;
        m.makeScale(r, r, r).setPosition(this.cur[i * 3], this.cur[i * 3 + 1], this.cur[i * 3 + 2]);
        this.halo.setMatrixAt(h, m);
        this.halo.setColorAt(h, c.setHex(kind[i] === 2 ? COLORS.vfObstacle : COLORS.vfInter));
        h++;
      }
    }
    this.activeKind = kind;
    if (changed) {
      this.agents.instanceColor.needsUpdate = true;
      this.dots.geometry.attributes.color.needsUpdate = true;
    }
    this.halo.count = h;
    if (h) {
      this.halo.instanceMatrix.needsUpdate = true;
      this.halo.instanceColor.needsUpdate = true;
    }
  }

  // CSS pixel position of agent i (relative to the canvas), or null behind the camera.
  screenPosition(i) {
    const v = new THREE.Vector3().fromArray(this.cur, i * 3).project(this.camera);
    if (v.z > 1) return null;
    const r = this.renderer.domElement.getBoundingClientRect();
    return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height };
  }

  // The agent drawn nearest to a click (within `radius` CSS px), or -1.
  pickAt(x, y, radius = 16) {
    const r = this.renderer.domElement.getBoundingClientRect();
    const v = new THREE.Vector3();
    let best = -1;
    let bestD = radius * radius;
    let bestZ = Infinity;
    for (let i = 0; i < this.d.n; i++) {
      v.fromArray(this.cur, i * 3).project(this.camera);
      if (v.z > 1 || v.z < -1) continue;
      const dx = r.left + ((v.x + 1) / 2) * r.width - x;
      const dy = r.top + ((1 - v.y) / 2) * r.height - y;
      const dd = dx * dx + dy * dy;
      if (dd < bestD - 1e-9 || (Math.abs(dd - bestD) < 1e-9 && v.z < bestZ)) {
        best = i;
        bestD = dd;
        bestZ = v.z;
      }
    }
    return best;
  }

  render() {
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    if (this.onRender) this.onRender();
  }
}
