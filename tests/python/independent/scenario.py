"""Scenario files read with the defaults of docs/scenarios.md (not skyform's parser).

Only the keys the cross-check uses are understood; any other key raises, so a test
cannot silently run a setup different from the one skyform runs.
"""

from __future__ import annotations

import copy
import math
try:
    import tomllib  # Python ≥ 3.11
except ModuleNotFoundError:  # pragma: no cover - older Pythons: the same parser from PyPI
    import tomli as tomllib
from dataclasses import dataclass, field

import numpy as np


def _merge(base: dict, over: dict) -> dict:
    """Deep merge of a variant over the file: tables key by key, values replace."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


class _Table:
    """Reads keys of one TOML table, with defaults; `done()` rejects leftovers."""

    def __init__(self, data: dict | None, path: str):
        self.data = dict(data or {})
        self.path = path

    def get(self, key, default=None):
        return self.data.pop(key, default)

    def sub(self, key) -> "_Table":
        return _Table(self.data.pop(key, None), f"{self.path}.{key}")

    def done(self):
        if self.data:
            raise ValueError(f"independent: keys not understood in {self.path}: {sorted(self.data)}")


def _reference(t: "_Table", path: str) -> dict:
    """One `[reference]` table (docs/scenarios.md) as the parameters of the generic curve
    ξ_r(t) = c + v t + r [cos(ω t + φ₀), sin(ω t + φ₀), 0] (hover: v = r = 0; line: r = 0;
    helix: v = [0, 0, climb])."""
    kind = t.get("kind")
    zero = [0.0, 0.0, 0.0]
    if kind == "hover":
        d = dict(c=t.get("position"), v=zero, r=0.0, w=0.0, ph=0.0)
    elif kind == "line":
        d = dict(c=t.get("start", zero), v=t.get("velocity"), r=0.0, w=0.0, ph=0.0)
    elif kind == "helix":
        d = dict(c=t.get("center", zero), v=[0.0, 0.0, t.get("climb", 0.0)], r=t.get("radius"),
                 w=t.get("rate"), ph=t.get("phase", 0.0))
    else:
        raise ValueError(f"independent: {path}.kind = {kind}")
    t.done()
    return d


class References:
    """ξ_r, ξ̇_r, ξ̈_r of every agent (rows), each its own curve plus its formation offset."""

    def __init__(self, curves: list, offsets: np.ndarray):
        self.c = np.array([c["c"] for c in curves], float) + offsets
        self.v = np.array([c["v"] for c in curves], float)
        self.r = np.array([c["r"] for c in curves], float)
        self.w = np.array([c["w"] for c in curves], float)
        self.ph = np.array([c["ph"] for c in curves], float)
        self.circular = bool(np.any(self.r != 0.0))
        self._memo = {}

    def at(self, t: float):
        """(ξ_r, ξ̇_r, ξ̈_r), each (N, 3); the last two times asked are remembered (an RK4
        step asks for t, t + h/2 twice and t + h, which is the next step's t)."""
        got = self._memo.get(t)
        if got is not None:
            return got
        x = self.c + self.v * t
        v = self.v
        a = np.zeros_like(x)
        if self.circular:
            ang = self.w * t + self.ph
            ca, sa = np.cos(ang), np.sin(ang)
            rw = self.r * self.w
            x = x + np.column_stack([self.r * ca, self.r * sa, np.zeros_like(ca)])
            v = v + np.column_stack([-rw * sa, rw * ca, np.zeros_like(ca)])
            a = np.column_stack([-rw * self.w * ca, -rw * self.w * sa, np.zeros_like(ca)])
        if len(self._memo) >= 2:
            self._memo.pop(next(iter(self._memo)))
        self._memo[t] = got = (x, v, a)
        return got

    @classmethod
    def concat(cls, refs: list["References"]) -> "References":
        """The agents of several References, in order."""
        out = cls.__new__(cls)
        for k in ("c", "v", "r", "w", "ph"):
            setattr(out, k, np.concatenate([getattr(r, k) for r in refs]))
        out.circular = any(r.circular for r in refs)
        out._memo = {}
        return out

    def travel(self):
        """Unit direction of travel t̂ = ξ̇_r/‖ξ̇_r‖ at t = 0 for straight references (0 at rest);
        None if some reference is circular (its travel direction turns)."""
        if self.circular:
            return None
        n = np.linalg.norm(self.v, axis=1)
        return np.where((n > 0)[:, None], self.v / np.where(n > 0, n, 1.0)[:, None], 0.0)


@dataclass
class Setup:
    name: str
    dt: float
    duration: float
    output_every: int
    limits: dict
    # vehicle
    mass: float
    gravity: float
    drag: np.ndarray
    inertia: np.ndarray
    arm: float
    model: str
    yaw_coefficient: float
    rotor_tau: float
    rotor_min: float | None
    rotor_max: float | None
    # reference, formation, initial state
    reference: References
    offsets: np.ndarray  # (N, 3), row 0 = leader
    p0: np.ndarray
    v0: np.ndarray
    att0: np.ndarray
    disturbances: list
    # controller
    yaw_d: float
    position: dict
    attitude: dict
    guard: dict
    omega_f: float
    filter_start: str
    rbf: dict | None
    planner: dict | None
    obstacles: list = field(default_factory=list)
    metrics: dict = field(default_factory=dict)
    # several worlds flown as one (batch.py): each agent's and each obstacle's world
    groups: np.ndarray | None = None
    obstacle_groups: np.ndarray | None = None

    @property
    def n_agents(self) -> int:
        return self.offsets.shape[0]


def _ptsmc_pos(t: _Table) -> dict:
    d = dict(kind="ptsmc", tc1=t.get("tc1", 0.5), tc2=t.get("tc2", 5.0), alpha1=t.get("alpha1", 2.0),
             beta1=t.get("beta1", 2.0), alpha2=t.get("alpha2", 1.0), beta2=t.get("beta2", 2.0),
             eta1=t.get("eta1", 0.35), eta2=t.get("eta2", 0.35), epsilon_n=t.get("epsilon_n", 0.2),
             boundary_layer=t.get("boundary_layer"), eps_sing=t.get("eps_sing", 1e-6))
    return d


def _ftsmc(t: _Table, k: tuple) -> dict:
    return dict(kind="ftsmc", k1=t.get("k1", k[0]), k2=t.get("k2", k[1]), k3=t.get("k3", k[2]),
                k4=t.get("k4", k[3]), a=t.get("a", 0.5), b=t.get("b", 1.5), p=t.get("p", 0.5),
                q=t.get("q", 1.5), eps_sing=t.get("eps_sing", 1e-6),
                derivative_limit=t.get("derivative_limit"))


def _build(name: str, doc: dict) -> Setup:
    top = _Table(doc, "")
    top.get("name"), top.get("description"), top.get("seed")
    sim = top.sub("simulation")
    dt, duration, out_every = sim.get("dt", 0.001), sim.get("duration", 20.0), sim.get("output_every", 10)
    integ = sim.get("integrator", "rk4")
    if integ != "rk4":
        raise ValueError("independent: only rk4")
    sim.get("parallel")
    lim = sim.sub("limits")
    limits = dict(max_error=lim.get("max_error", 1000.0), max_speed=lim.get("max_speed", 1000.0),
                  max_tilt=math.radians(lim.get("max_tilt_deg", 90.0)))
    lim.done()
    sim.done()

    veh = top.sub("vehicle")
    rot = veh.sub("rotors")
    mass, g = veh.get("mass", 1.1), veh.get("gravity", 9.81)
    drag = np.array(veh.get("drag", [0.1, 0.1, 0.1]), float)
    inertia = np.array(veh.get("inertia", [1.22, 1.22, 1.22]), float)
    arm, model = veh.get("arm", 0.21), veh.get("model", "paper")
    kappa, rtau = rot.get("yaw_coefficient", 0.016), rot.get("time_constant", 0.0)
    rmin, rmax = rot.get("min_thrust"), rot.get("max_thrust")
    rot.done(), veh.done()

    ref = top.sub("reference")
    if not ref.data:  # no table: the §4.1 helix [cos 0.5t, sin 0.5t, 0.5t]
        leader = dict(c=[0.0, 0.0, 0.0], v=[0.0, 0.0, 0.5], r=1.0, w=0.5, ph=0.0)
    else:
        leader = _reference(ref, "reference")

    form = top.sub("formation")
    offs = [[0.0, 0.0, 0.0]] + [list(o) for o in form.get("offsets", [])]
    form.get("followers")
    refs = form.get("references")
    form.done()
    offsets = np.array(offs, float)
    curves = [leader] * len(offs)
    if refs is not None:  # one per follower, replacing the leader's (still plus the offset)
        if len(refs) != len(offs) - 1:
            raise ValueError("independent: formation.references needs one per follower")
        curves = [leader] + [_reference(_Table(r, f"formation.references[{i}]"), "formation.references")
                             for i, r in enumerate(refs)]
    reference = References(curves, offsets)

    ini = top.sub("initial")
    p0 = np.array(ini.get("position", [0.0, 0.0, 0.0]), float)
    v0 = np.array(ini.get("velocity", [0.0, 0.0, 0.0]), float)
    att0 = np.radians(np.array(ini.get("attitude_deg", [0.0, 0.0, 0.0]), float))
    from_ref = ini.get("from_reference", False)
    ini.done()
    if from_ref:
        p0_all = reference.at(0.0)[0].copy()
        v0 = np.zeros(3)
    else:
        p0_all = p0[None, :] + offsets

    dists = []
    for i, d in enumerate(top.get("disturbance", [])):
        dt_ = _Table(d, f"disturbance[{i}]")
        k = dt_.get("kind")
        axis = "xyz".index(dt_.get("axis", "z"))
        if k == "constant":
            dists.append((axis, "constant", dict(value=dt_.get("value"))))
        elif k == "sine":
            dists.append((axis, "sine", dict(amplitude=dt_.get("amplitude"), frequency=dt_.get("frequency"),
                                            phase=dt_.get("phase", 0.0))))
        else:
            raise ValueError(f"independent: disturbance kind {k}")
        dt_.done()

    ctl = top.sub("controller")
    yaw_d = math.radians(ctl.get("yaw_deg", 0.0))
    pos = ctl.sub("position")
    pk = pos.get("kind", "ptsmc")
    position = _ptsmc_pos(pos) if pk == "ptsmc" else _ftsmc(pos, (1.0, 1.0, 2.0, 2.0))
    pos.done()
    att = ctl.sub("attitude")
    ak = att.get("kind", "ptsmc")
    if ak == "ptsmc":
        attitude = dict(kind="ptsmc", tc3=att.get("tc3", 1.0), tc4=att.get("tc4", 0.5),
                        alpha3=att.get("alpha3", 50.0), beta3=att.get("beta3", 150.0),
                        alpha4=att.get("alpha4", 100.0), beta4=att.get("beta4", 200.0),
                        eta3=att.get("eta3", 0.25), eta4=att.get("eta4", 0.15),
                        eps_sing=att.get("eps_sing", 1e-6))
    else:
        attitude = _ftsmc(att, (5.0, 5.0, 20.0, 20.0))
    att.done()
    gd = ctl.sub("guard")
    guard = dict(uz_floor=gd.get("uz_floor", True), uz_min=gd.get("uz_min", 1.0))
    if gd.get("max_tilt_deg") is not None or gd.get("max_thrust") is not None:
        raise ValueError("independent: tilt/thrust limits not implemented")
    gd.done()
    flt = ctl.sub("filter")
    omega_f = flt.get("omega", 40.0)
    filter_start = flt.get("start", "attitude")
    if filter_start not in ("attitude", "command"):
        raise ValueError(f"independent: controller.filter.start = {filter_start}")
    flt.done()
    has_est = "estimator" in ctl.data  # an empty table is the estimator with its defaults
    est = ctl.sub("estimator")
    rbf = None
    if has_est:
        if est.get("kind", "rbf") != "rbf":
            raise ValueError("independent: only the rbf estimator")
        rbf = dict(inputs=est.get("inputs", ["ez", "ez_dot", "sz"]),
                   centers=np.array(est.get("centers", [[-6, -3, 0, 3, 6], [-4, -2, 0, 2, 4],
                                                        [-8, -4, 0, 4, 8]]), float),
                   width=est.get("width", 8.0), learning_rate=est.get("learning_rate", 1.0),
                   c_w=est.get("c_w"), leakage=est.get("leakage"))
    est.done()
    ctl.done()

    has_planner = "planner" in top.data  # an empty table is the planner with its defaults
    pl = top.sub("planner")
    planner = None
    if has_planner:
        vf = pl.sub("virtual_force")
        planner = dict(c1=pl.get("c1", 1.0), c2=pl.get("c2", 2.0), k_rep=pl.get("k_rep", 50.0),
                       range=pl.get("range", 5.0), min_distance=pl.get("min_distance", 0.1),
                       attraction_limit=pl.get("attraction_limit"),
                       vf_enabled=vf.get("enabled", True), rule=vf.get("rule", "keep-right"),
                       alpha=math.radians(vf.get("alpha_deg", 10.0)),
                       beta=math.radians(vf.get("beta_deg", 10.0)),
                       gate=vf.get("gate", "pressing"), obstacle_slide=vf.get("obstacle", "fade"))
        if planner["rule"] not in ("paper", "head-on", "detour", "keep-right"):
            raise ValueError(f"independent: virtual-force rule {planner['rule']}")
        if planner["gate"] not in ("pressing", "always") or planner["obstacle_slide"] not in ("fade", "detour"):
            raise ValueError("independent: keep-right gate/obstacle option")
        vf.done()
    pl.done()
    obstacles = [(np.array(o["center"], float), float(o["radius"])) for o in top.get("obstacles", [])]
    met = top.sub("metrics")
    arm_ = arm
    metrics = dict(position_tol=met.get("position_tol", 0.01), attitude_tol=met.get("attitude_tol", 0.01),
                   steady_window=tuple(met.get("steady_window", [10.0, 20.0])),
                   stuck_time=met.get("stuck_time", 10.0), stall_fraction=met.get("stall_fraction", 0.1),
                   stall_lag=met.get("stall_lag", 1.0), pair_range=met.get("pair_range", 5.0),
                   capture_distance=met.get("capture_distance", 10.0),
                   capture_time=met.get("capture_time", 20.0))
    prop = met.get("propeller_radius", 0.127)
    metrics["safety_distance"] = met.get("safety_distance", 2.0 * (arm_ + prop))
    met.done()
    # collisions switched off: bodies pass through each other, as this side models them
    col = top.sub("collisions")
    if col.data and col.get("enabled", True) is not False:
        raise ValueError("independent: [collisions] is not modelled; only enabled = false")
    col.get("on_contact")
    col.get("body_radius")
    col.done()
    top.done()

    return Setup(name=name, dt=dt, duration=duration, output_every=out_every, limits=limits, mass=mass, gravity=g,
                 drag=drag, inertia=inertia, arm=arm, model=model, yaw_coefficient=kappa,
                 rotor_tau=rtau, rotor_min=rmin, rotor_max=rmax, reference=reference,
                 offsets=offsets, p0=p0_all, v0=v0, att0=att0, disturbances=dists, yaw_d=yaw_d,
                 position=position, attitude=attitude, guard=guard, omega_f=omega_f,
                 filter_start=filter_start, rbf=rbf,
                 planner=planner, obstacles=obstacles, metrics=metrics)


def _set_path(doc: dict, path: str, value):
    keys = path.split(".")
    for k in keys[:-1]:
        doc = doc.setdefault(k, {})
    doc[keys[-1]] = value


def load_scenario(path: str, overrides: dict | None = None) -> dict[str, Setup]:
    """All variants of a scenario file, by name ("default" without variants).

    `overrides` maps dotted paths to values, like `skyform run --set PATH=VALUE`: a plain
    path changes the file before the variants are merged, `variant:path` only that variant.
    """
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    per_variant: dict[str, dict] = {}
    for k, v in (overrides or {}).items():
        if ":" in k:
            name, p = k.split(":", 1)
            per_variant.setdefault(name, {})[p] = v
        else:
            _set_path(doc, k, v)
    variants = doc.pop("variants", None)
    name = doc.get("name", "scenario")
    if not variants:
        return {"default": _build(name, doc)}
    out = {}
    for v in variants:
        v = dict(v)
        vname = v.pop("name")
        merged = _merge(doc, v)
        for p, val in per_variant.get(vname, {}).items():
            _set_path(merged, p, val)
        out[vname] = _build(name, merged)
    return out
