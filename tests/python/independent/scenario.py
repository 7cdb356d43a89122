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


@dataclass
class Reference:
    kind: str
    p: dict

    def at(self, t: float):
        """ξ_r, ξ̇_r, ξ̈_r of the leader at time t (docs/scenarios.md `[reference]`)."""
        if self.kind == "hover":
            x = np.array(self.p["position"], float)
            return x, np.zeros(3), np.zeros(3)
        if self.kind == "line":
            s, v = np.array(self.p["start"], float), np.array(self.p["velocity"], float)
            return s + v * t, v.copy(), np.zeros(3)
        c, r, w, vz, ph = (np.array(self.p["center"], float), self.p["radius"], self.p["rate"],
                           self.p["climb"], self.p["phase"])
        a = w * t + ph
        x = c + np.array([r * math.cos(a), r * math.sin(a), vz * t])
        v = np.array([-r * w * math.sin(a), r * w * math.cos(a), vz])
        acc = np.array([-r * w * w * math.cos(a), -r * w * w * math.sin(a), 0.0])
        return x, v, acc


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
    reference: Reference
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
        kind, rp = "helix", dict(center=[0.0, 0.0, 0.0], radius=1.0, rate=0.5, climb=0.5, phase=0.0)
    else:
        kind = ref.get("kind")
        if kind == "hover":
            rp = dict(position=ref.get("position"))
        elif kind == "line":
            rp = dict(start=ref.get("start", [0.0, 0.0, 0.0]), velocity=ref.get("velocity"))
        elif kind == "helix":
            rp = dict(center=ref.get("center", [0.0, 0.0, 0.0]), radius=ref.get("radius"),
                      rate=ref.get("rate"), climb=ref.get("climb", 0.0), phase=ref.get("phase", 0.0))
        else:
            raise ValueError(f"independent: reference kind {kind}")
    ref.done()
    reference = Reference(kind, rp)

    form = top.sub("formation")
    offs = [[0.0, 0.0, 0.0]] + [list(o) for o in form.get("offsets", [])]
    form.get("followers")
    form.done()
    offsets = np.array(offs, float)

    ini = top.sub("initial")
    p0 = np.array(ini.get("position", [0.0, 0.0, 0.0]), float)
    v0 = np.array(ini.get("velocity", [0.0, 0.0, 0.0]), float)
    att0 = np.radians(np.array(ini.get("attitude_deg", [0.0, 0.0, 0.0]), float))
    from_ref = ini.get("from_reference", False)
    ini.done()
    if from_ref:
        p0_all = reference.at(0.0)[0][None, :] + offsets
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
                       beta=math.radians(vf.get("beta_deg", 10.0)))
        vf.done()
    pl.done()
    obstacles = [(np.array(o["center"], float), float(o["radius"])) for o in top.get("obstacles", [])]
    top.get("metrics")
    top.done()

    return Setup(name=name, dt=dt, duration=duration, output_every=out_every, limits=limits, mass=mass, gravity=g,
                 drag=drag, inertia=inertia, arm=arm, model=model, yaw_coefficient=kappa,
                 rotor_tau=rtau, rotor_min=rmin, rotor_max=rmax, reference=reference,
                 offsets=offsets, p0=p0_all, v0=v0, att0=att0, disturbances=dists, yaw_d=yaw_d,
                 position=position, attitude=attitude, guard=guard, omega_f=omega_f,
                 filter_start=filter_start, rbf=rbf,
                 planner=planner, obstacles=obstacles)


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
