"""The simulation loop: control evaluated from the step-start state and held (ZOH) while
the stacked state of every agent advances one classical RK4 step (docs/scenarios.md
`simulation.dt`). Every step is recorded (metrics.py reads them all, as docs/outputs.md
says the metrics do); `Run.sampled()` gives the `output_every` samples of timeseries.csv."""

from __future__ import annotations

import math

import numpy as np

from . import apf, laws, plants
from .scenario import Setup


class Layout:
    """Column slices of the stacked state matrix Y (agents × columns)."""

    def __init__(self, blocks):
        self.s, c = {}, 0
        for name, width in blocks:
            self.s[name] = slice(c, c + width)
            c += width
        self.width = c
        self.order = [name for name, _ in blocks]

    def __getitem__(self, name):
        return self.s[name]

    def __contains__(self, name):
        return name in self.s


def rk4_step(f, t, Y, h, held):
    """One classical Runge–Kutta step of Ẏ = f(t, Y, held) with `held` constant."""
    k1 = f(t, Y, held)
    k2 = f(t + 0.5 * h, Y + (0.5 * h) * k1, held)
    k3 = f(t + 0.5 * h, Y + (0.5 * h) * k2, held)
    k4 = f(t + h, Y + h * k3, held)
    return Y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


_HELD_PARTS = {"vf_a": ("on_a", "i_a"), "vf_o": ("on_o", "i_o")}


class World:
    """One scenario's agents, their stacked state and the laws that move it.

    Options where the docs leave the implementation open (defaults: the first reading;
    docs/crosscheck.md, "Fitted", says which values skyform uses and how they were found):

    - `filter_start`: overrides the scenario's `controller.filter.start`: "command"
      x_f(0) = A_d(0) or "attitude" x_f(0) = A(0) (skyform's default).
    - `ftsmc_guard_both`: also evaluate the non-singular |e|^{b−1} at max(|e|, ε_sing).
    - `rotor_start`: rotor thrusts at t = 0 with motor lag: "command" (the first command)
      or "hover" (m g / 4 each).
    - `spin`: sign of each rotor's yaw reaction κ f_i (rotors at +x, +y, −x, −y).
    - `renormalise`: q ← q/‖q‖ after each step; `stage_normalise`: the thrust direction
      R(q)e₃ of each RK4 stage from q/‖q‖.
    - `planner_held`: parts of Γ computed at the step start and held over the RK4 step:
      "s_a" the inter-agent repulsion, "on_a" / "on_o" the inter-agent / obstacle trigger,
      "vf_a" / "vf_o" the whole inter-agent / obstacle virtual force (trigger and ι), "s_o"
      the obstacle repulsion. Everything else is evaluated at every stage (ι from the
      held or stage ς; under keep-right a held "on_a" holds its ι_ij too).
    - `parallel_tol`: sine of the angle below which two vectors count as parallel in the
      virtual-force directions.
    - `perturb`: added to the initial positions (N, 3), for sensitivity spreads.
    """

    def __init__(self, su: Setup, filter_start=None, ftsmc_guard_both=False,
                 rotor_start="command", spin=(1, -1, 1, -1), renormalise=True,
                 stage_normalise=False, planner_held=(), parallel_tol=1e-9, perturb=None):
        self.su = su
        self.filter_start = filter_start or su.filter_start
        self.gb = ftsmc_guard_both
        self.rotor_start = rotor_start
        self.renormalise = renormalise
        self.stage_normalise = stage_normalise
        self.held_keys = [p for k in planner_held for p in _HELD_PARTS.get(k, (k,))]
        self.planner = None if su.planner is None else {**su.planner, "parallel_tol": parallel_tol}
        if self.planner is not None and self.planner["rule"] == "keep-right" and "on_a" in self.held_keys:
            self.held_keys.append("i_a")  # keep-right's ι_ij is part of the held pair term (model.md §3.12)
        groups = np.zeros(su.n_agents, int) if su.groups is None else su.groups
        og = np.zeros(len(su.obstacles), int) if su.obstacle_groups is None else su.obstacle_groups
        self.obst = (np.array([c for c, _ in su.obstacles], float).reshape(-1, 3),
                     np.array([r for _, r in su.obstacles], float), groups[:, None] == og[None, :])
        if self.planner is not None and su.groups is not None:
            self.planner["same"] = groups[:, None] == groups[None, :]
        self.perturb = perturb
        self.N = su.n_agents
        self.rigid = su.model == "rigid-body"
        self.lag = self.rigid and su.rotor_tau > 0.0
        blocks = [("P", 3), ("V", 3)]
        blocks += [("q", 4), ("w", 3)] if self.rigid else [("A", 3), ("Ad", 3)]
        if self.lag:
            blocks.append(("f", 4))
        blocks += [("xf", 3), ("xfd", 3)]
        self.rbf = laws.Rbf(su.rbf, su.position) if su.rbf is not None else None
        if self.rbf is not None:
            blocks.append(("W", self.rbf.n))
        if su.planner is not None:
            blocks += [("xi", 3), ("xid", 3)]
        self.L = Layout(blocks)
        self.G = np.array([0.0, 0.0, su.gravity])
        self.K = su.drag / su.mass
        self._dist_memo = (None, None)
        if self.rigid:
            self.M = plants.mixer(su.arm, su.yaw_coefficient, spin)
            self.Minv = np.linalg.inv(self.M)
            self.J = su.inertia

    # -- reference and disturbance ------------------------------------------------------
    def disturbance(self, t):
        if self._dist_memo[0] == t:
            return self._dist_memo[1]
        F = np.zeros(3)
        for axis, kind, p in self.su.disturbances:
            if kind == "constant":
                F[axis] += p["value"]
            else:
                F[axis] += p["amplitude"] * math.sin(p["frequency"] * t + p["phase"])
        self._dist_memo = (t, F)
        return F

    def initial_state(self):
        su, L = self.su, self.L
        Y = np.zeros((self.N, L.width))
        Y[:, L["P"]] = su.p0 if self.perturb is None else su.p0 + self.perturb
        Y[:, L["V"]] = su.v0
        att = np.tile(su.att0, (self.N, 1))
        if self.rigid:
            Y[:, L["q"]] = plants.quat_from_euler(att)
        else:
            Y[:, L["A"]] = att
        if su.planner is not None:
            Y[:, L["xi"]] = su.reference.at(0.0)[0]  # plan starts at the reference, at rest
        return Y

    def attitude(self, Y):
        """A and Ȧ as the controller reads them."""
        L = self.L
        if not self.rigid:
            return Y[:, L["A"]], Y[:, L["Ad"]]
        A = plants.euler_from_quat(Y[:, L["q"]])
        W = plants.euler_rate_matrix(A)
        Adot = np.linalg.solve(W, Y[:, L["w"]][:, :, None])[:, :, 0]
        return A, Adot

    # -- the controller, evaluated once per step ----------------------------------------
    def control(self, t, Y, first):
        su, L = self.su, self.L
        xr, xrd, xrdd = su.reference.at(t)
        N = self.N
        vf_a = vf_o = np.zeros(N, bool)
        parts = None
        if su.planner is not None:
            xi, xid = Y[:, L["xi"]], Y[:, L["xid"]]
            xidd, parts = apf.planner_accel(self.planner, xi, xid, xr, xrd, self.obst)
            vf_a, vf_o = parts["on_a"], parts["on_o"]
        else:
            xi, xid, xidd = xr, xrd, xrdd
        P, V = Y[:, L["P"]], Y[:, L["V"]]
        E, Ed = P - xi, V - xid
        Fhat = np.zeros((N, 3))
        h = sz = None
        pc = su.position
        if pc["kind"] == "ptsmc":
            S, Psidot = laws.ptsmc_surface(pc, E, Ed)
            if self.rbf is not None:
                sz = S[:, 2]
                h = self.rbf.features(E[:, 2], Ed[:, 2], sz)
                Fhat[:, 2] = (Y[:, L["W"]] * h).sum(axis=1)
            U = laws.ptsmc_position(pc, S, Psidot, xidd, V, self.K, self.G, Fhat)
        else:
            if self.rbf is not None:
                raise ValueError("independent: RBF with FTSMC not implemented")
            U = self.G + self.K * V + xidd - Fhat + laws.ftsmc(pc, E, Ed, self.gb)
        T, Ad, guarded, infeasible = laws.extract(U, su.mass, su.yaw_d, su.guard)
        A, Adot = self.attitude(Y)
        if first:
            Y[:, L["xf"]] = Ad if self.filter_start == "command" else A
            Y[:, L["xfd"]] = 0.0
        xf, xfd = Y[:, L["xf"]], Y[:, L["xfd"]]
        w2 = su.omega_f ** 2
        Add = w2 * (Ad - xf) - 2.0 * su.omega_f * xfd
        ac = su.attitude
        if ac["kind"] == "ptsmc":
            tau = laws.ptsmc_attitude(ac, A - xf, Adot - xfd, Add)
        else:
            tau = Add + laws.ftsmc(ac, A - xf, Adot - xfd, self.gb)
        held = dict(T=T, tau=tau, Ad=Ad)
        if self.rbf is not None:
            held["learn"] = self.rbf.lr * h * sz[:, None]  # the held part of Ŵ̇ (eq 35)
        if parts is not None:
            held["planner"] = {k: parts[k] for k in self.held_keys}
        if self.rigid:
            held["fcmd"] = self.rotor_commands(Y, A, Adot, T, tau)
            if first and self.lag:
                Y[:, L["f"]] = held["fcmd"] if self.rotor_start == "command" else su.mass * su.gravity / 4
        rec = dict(P=P, V=V, xd=xi, xdv=xid, xr=xr, xrv=xrd, A=A, Ad=Ad, xf=xf, T=T, tau=tau,
                   fz=np.full(N, self.disturbance(t)[2]), fz_hat=Fhat[:, 2],
                   w_max=(np.abs(Y[:, L["W"]]).max(axis=1) if self.rbf is not None else np.zeros(N)),
                   gamma=np.sqrt((xidd * xidd).sum(axis=1)) if parts is not None else np.zeros(N),
                   guarded=guarded, infeasible=infeasible, vf_inter=vf_a, vf_obstacle=vf_o)
        return held, rec

    def rotor_commands(self, Y, A, Adot, T, tau):
        """τ_b = J(Wτ + ẆȦ) + ω × Jω, then the inverse mixer and the limits (docs/scenarios.md)."""
        L = self.L
        w = Y[:, L["w"]]
        W = plants.euler_rate_matrix(A)
        Wd = plants.euler_rate_matrix_dot(A, Adot)
        wdot = np.einsum("nij,nj->ni", W, tau) + np.einsum("nij,nj->ni", Wd, Adot)
        tb = self.J * wdot + np.cross(w, self.J * w)
        f = np.column_stack([T, tb]) @ self.Minv.T
        lo = -np.inf if self.su.rotor_min is None else self.su.rotor_min
        hi = np.inf if self.su.rotor_max is None else self.su.rotor_max
        return np.clip(f, lo, hi)

    def diverged(self, Y, t):
        """Non-finite state, or beyond `simulation.limits` (docs/scenarios.md)."""
        L, lim = self.L, self.su.limits
        if not np.isfinite(Y).all():
            return True
        xi = Y[:, L["xi"]] if self.su.planner is not None else self.su.reference.at(t)[0]
        A = self.attitude(Y)[0]
        e, v = Y[:, L["P"]] - xi, Y[:, L["V"]]
        return bool((np.sqrt((e * e).sum(axis=1)) > lim["max_error"]).any()
                    or (np.sqrt((v * v).sum(axis=1)) > lim["max_speed"]).any()
                    or (np.abs(A[:, :2]) > lim["max_tilt"]).any())

    # -- the dynamics, evaluated at every RK4 stage -------------------------------------
    def deriv(self, t, Y, held):
        su, L = self.su, self.L
        blocks = {}
        V = Y[:, L["V"]]
        F = self.disturbance(t)
        blocks["P"] = V
        if self.rigid:
            q, w = Y[:, L["q"]], Y[:, L["w"]]
            qn = q / np.linalg.norm(q, axis=1)[:, None] if self.stage_normalise else q
            f = Y[:, L["f"]] if self.lag else held["fcmd"]
            wrench = f @ self.M.T  # [T, τx, τy, τz]
            thrust_dir = plants.quat_rotate_e3(qn)
            blocks["V"] = -self.G + (wrench[:, 0] / su.mass)[:, None] * thrust_dir - self.K * V + F
            blocks["q"] = plants.quat_rate(q, w)
            blocks["w"] = (wrench[:, 1:] - np.cross(w, self.J * w)) / self.J
            if self.lag:
                blocks["f"] = (held["fcmd"] - f) / su.rotor_tau
        else:
            blocks["V"] = (-self.G + (held["T"] / su.mass)[:, None] * plants.thrust_direction(Y[:, L["A"]])
                           - self.K * V + F)
            blocks["A"] = Y[:, L["Ad"]]
            blocks["Ad"] = held["tau"]
        xf, xfd = Y[:, L["xf"]], Y[:, L["xfd"]]
        blocks["xf"] = xfd
        blocks["xfd"] = su.omega_f ** 2 * (held["Ad"] - xf) - 2.0 * su.omega_f * xfd
        if self.rbf is not None:
            W = Y[:, L["W"]]
            blocks["W"] = held["learn"] - self.rbf.c_w * laws.sig(W, self.rbf.power) - self.rbf.leak * W
        if su.planner is not None:
            xr, xrd, _ = su.reference.at(t)
            xi, xid = Y[:, L["xi"]], Y[:, L["xid"]]
            blocks["xi"] = xid
            blocks["xid"] = apf.planner_accel(self.planner, xi, xid, xr, xrd, self.obst, held["planner"])[0]
        return np.concatenate([blocks[name] for name in L.order], axis=1)


# Every-step records: key -> trailing shape (per agent); bool for flags.
_RECORD = dict(P=(3,), V=(3,), xd=(3,), xdv=(3,), xr=(3,), xrv=(3,), A=(3,), Ad=(3,), xf=(3,),
               T=(), tau=(3,), fz=(), fz_hat=(), w_max=(), gamma=(),
               guarded="b", infeasible="b", vf_inter="b", vf_obstacle="b")


class Run:
    """The result of `simulate`: `steps` holds every step's record, (steps, agents, ...),
    from t = 0 to the last step before the end or the divergence; `status` is
    ("completed", None) or ("diverged", t)."""

    def __init__(self, su, steps, status):
        self.su, self.steps, self.status = su, steps, status

    def sampled(self):
        """The records of timeseries.csv: every `output_every`-th step and the last one,
        plus the derived E = P − ξ_d; dict of (samples, agents, ...) arrays."""
        n = self.steps["t"].shape[0]
        idx = np.arange(0, n, self.su.output_every)
        if self.status[0] == "completed" and idx[-1] != n - 1:
            idx = np.append(idx, n - 1)
        out = {k: v[idx] for k, v in self.steps.items()}
        out["E"] = out["P"] - out["xd"]
        return out


def simulate(su: Setup, duration=None, **options) -> Run:
    """Run `su` with the options of `World`."""
    world = World(su, **options)
    L = world.L
    dt = su.dt
    n = int(round((duration if duration is not None else su.duration) / dt))
    Y = world.initial_state()
    N = world.N
    steps = {k: np.zeros((n + 1, N), bool) if s == "b" else np.empty((n + 1, N) + s)
             for k, s in _RECORD.items()}
    steps["t"] = np.arange(n + 1) * dt
    status = ("completed", None)
    last = n
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(n + 1):
            t = k * dt
            held, rec = world.control(t, Y, k == 0)
            for key, v in rec.items():
                steps[key][k] = v
            if k == n:
                break
            Y = rk4_step(world.deriv, t, Y, dt, held)
            if world.rigid and world.renormalise:
                q = Y[:, L["q"]]
                Y[:, L["q"]] = q / np.linalg.norm(q, axis=1)[:, None]
            if world.diverged(Y, t + dt):
                status, last = ("diverged", t + dt), k
                break
    if last < n:
        steps = {k: v[: last + 1] for k, v in steps.items()}
    return Run(su, steps, status)
