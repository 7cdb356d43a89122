// The run data skyform inlines into replay.html (format 1, written by src/replay/mod.rs):
// JSON with the kept frame times and base64 little-endian float32 arrays, frame-major:
// value (frame k, agent i, axis a) at (k * agents + i) * 3 + a.

function f32(b64) {
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}

export function decode(raw) {
  if (raw.format !== 1) throw new Error(`replay data format ${raw.format} is not supported`);
  const n = raw.agents;
  const t = Float64Array.from(raw.t);
  const K = t.length;
  const d = {
    ...raw,
    n,
    t,
    K,
    p: f32(raw.p),
    att: f32(raw.att),
    xd: f32(raw.xd),
    xr: f32(raw.xr),
    vf: [],
  };
  for (const name of ['p', 'att', 'xd', 'xr']) {
    if (d[name].length !== K * n * 3) throw new Error(`replay data: ${name} has ${d[name].length} values, expected ${K * n * 3}`);
  }
  const vf = f32(raw.vf);
  for (let j = 0; j + 3 < vf.length; j += 4) {
    d.vf.push({ agent: vf[j], kind: vf[j + 1] === 1 ? 'obstacle' : 'inter-agent', start: vf[j + 2], end: vf[j + 3] });
  }
  d.vf.sort((a, b) => a.start - b.start);
  return d;
}

// Frame k and fraction f in [0, 1] with t[k] + f (t[k+1] - t[k]) = time (clamped).
export function locate(d, time) {
  const t = d.t;
  if (time <= t[0] || d.K === 1) return { k: 0, f: 0 };
  if (time >= t[d.K - 1]) return { k: d.K - 1, f: 0 };
  let lo = 0;
  let hi = d.K - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= time) lo = mid;
    else hi = mid;
  }
  return { k: lo, f: (time - t[lo]) / (t[hi] - t[lo]) };
}

// Linear interpolation of agent i's vector in `arr` at (k, f) into out[o..o+3].
export function sample(d, arr, k, f, i, out, o = 0) {
  const a = (k * d.n + i) * 3;
  if (f === 0 || k + 1 >= d.K) {
    out[o] = arr[a];
    out[o + 1] = arr[a + 1];
    out[o + 2] = arr[a + 2];
    return out;
  }
  const b = a + d.n * 3;
  out[o] = arr[a] + f * (arr[b] - arr[a]);
  out[o + 1] = arr[a + 1] + f * (arr[b + 1] - arr[a + 1]);
  out[o + 2] = arr[a + 2] + f * (arr[b + 2] - arr[a + 2]);
  return out;
}

// |E| = |P - xi_d| of agent i at every kept frame (docs/outputs.md: E = P - xi_d).
export function errorSeries(d, i) {
  const e = new Float64Array(d.K);
  for (let k = 0; k < d.K; k++) {
    const a = (k * d.n + i) * 3;
    e[k] = Math.hypot(d.p[a] - d.xd[a], d.p[a + 1] - d.xd[a + 1], d.p[a + 2] - d.xd[a + 2]);
  }
  return e;
}
