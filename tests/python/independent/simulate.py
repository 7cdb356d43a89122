"""The simulation loop: control evaluated from the step-start state and held (ZOH) while
the stacked state of every agent advances one classical RK4 step (spec §9)."""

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


class World:
    """One scenario's agents, their stacked state and the laws that move it.

    Options where the spec and docs leave the implementation open (defaults: the
    spec's text or our first reading; docs/crosscheck.md says which values skyform uses
    and how they were found):

    - `filter_start`: overrides the scenario's `controller.filter.start`: "command"
      x_f(0) = A_d(0) (spec §5) or "attitude" x_f(0) = A(0) (skyform's default).
    - `ftsmc_guard_both`: also evaluate the non-singular |e|^{b−1} at max(|e|, ε_sing).
    - `rotor_start`: rotor thrusts at t = 0 with motor lag: "command" (the first command)
      or "hover" (m g / 4 each).
    - `spin`: sign of each rotor's yaw reaction κ f_i (rotors at +x, +y, −x, −y).
    - `renormalise`: q ← q/‖q‖ after each step; `stage_normalise`: the thrust direction
      R(q)e₃ of each RK4 stage from q/‖q‖.
    - `planner_held`: parts of Γ computed at the step start and held over the RK4 step:
      "s_a" the inter-agent repulsion, "vf_a" the inter-agent virtual force (trigger and
      ι), "s_o" the obstacle repulsion, "vf_o" the obstacle virtual force, "on_o" only the
      obstacle trigger. Everything else is evaluated at every stage.
    - `parallel_tol`: sine of the angle below which two vectors count as parallel in the
      virtual-force directions.
    """

    def __init__(self, su: Setup, filter_start=None, ftsmc_guard_both=False,
                 rotor_start="command", spin=(1, -1, 1, -1), renormalise=True,
                 stage_normalise=False, planner_held=(), parallel_tol=1e-9):
        self.su = su
        self.filter_start = filter_start or su.filter_start
        self.gb = ftsmc_guard_both
        self.rotor_start = rotor_start
        self.renormalise = renormalise
        self.stage_normalise = stage_normalise
        self.planner_held = planner_held
        self.planner = None if su.planner is None else {**su.planner, "parallel_tol": parallel_tol}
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
        if self.rigid:
            self.M = plants.mixer(su.arm, su.yaw_coefficient, spin)
            self.Minv = np.linalg.inv(self.M)
            self.J = su.inertia

    # -- reference and disturbance ------------------------------------------------------
    def reference(self, t):
        x, v, a = self.su.reference.at(t)
        return x[None, :] + self.su.offsets, np.tile(v, (self.N, 1)), np.tile(a, (self.N, 1))

    def disturbance(self, t):
        F = np.zeros(3)
        for axis, kind, p in self.su.disturbances:
            if kind == "constant":
                F[axis] += p["value"]
            else:
                F[axis] += p["amplitude"] * math.sin(p["frequency"] * t + p["phase"])
        return F

    def initial_state(self):
        su, L = self.su, self.L
        Y = np.zeros((self.N, L.width))
        Y[:, L["P"]] = su.p0
        Y[:, L["V"]] = su.v0
        att = np.tile(su.att0, (self.N, 1))
        if self.rigid:
            Y[:, L["q"]] = plants.quat_from_euler(att)
        else:
            Y[:, L["A"]] = att
        if su.planner is not None:
            Y[:, L["xi"]] = self.reference(0.0)[0]  # plan starts at the reference, at rest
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
        xr, xrd, xrdd = self.reference(t)
        vf_a = vf_o = np.zeros(self.N, bool)
        if su.planner is not None:
            xi, xid = Y[:, L["xi"]], Y[:, L["xid"]]
            xidd, parts = apf.planner_accel(self.planner, xi, xid, xi, xr, xrd, su.obstacles)
            vf_a, vf_o = parts["on_a"], parts["on_o"]
        else:
            xi, xid, xidd = xr, xrd, xrdd
        P, V = Y[:, L["P"]], Y[:, L["V"]]
        E, Ed = P - xi, V - xid
        Fhat = np.zeros((self.N, 3))
        h = sz = None
        pc = su.position
        if pc["kind"] == "ptsmc":
            S, Psidot = laws.ptsmc_surface(pc, E, Ed)
            if self.rbf is not None:
                sz = S[:, 2]
                h = self.rbf.features(E[:, 2], Ed[:, 2], sz)
                Fhat[:, 2] = np.einsum("ij,ij->i", Y[:, L["W"]], h)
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
        held = dict(T=T, tau=tau, Ad=Ad, h=h, sz=sz)
        if su.planner is not None:
            held["planner"] = parts
        if self.rigid:
            held["fcmd"] = self.rotor_commands(Y, A, Adot, T, tau)
            if first and self.lag:
                Y[:, L["f"]] = held["fcmd"] if self.rotor_start == "command" else su.mass * su.gravity / 4
        rec = dict(P=P.copy(), V=V.copy(), xd=xi.copy(), A=A.copy(), Ad=Ad, T=T, tau=tau,
                   fz=np.full(self.N, self.disturbance(t)[2]), fz_hat=Fhat[:, 2].copy(), xr=xr, E=E,
                   xf=xf.copy(), U=U, guarded=guarded, infeasible=infeasible, vf_inter=vf_a,
                   vf_obstacle=vf_o)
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
        if not np.all(np.isfinite(Y)):
            return True
        xi = Y[:, L["xi"]] if self.su.planner is not None else self.reference(t)[0]
        A = self.attitude(Y)[0]
        return bool(np.any(np.linalg.norm(Y[:, L["P"]] - xi, axis=1) > lim["max_error"])
                    or np.any(np.linalg.norm(Y[:, L["V"]], axis=1) > lim["max_speed"])
                    or np.any(np.abs(A[:, :2]) > lim["max_tilt"]))

    # -- the dynamics, evaluated at every RK4 stage -------------------------------------
    def deriv(self, t, Y, held):
        su, L = self.su, self.L
        D = np.zeros_like(Y)
        V = Y[:, L["V"]]
        F = self.disturbance(t)
        D[:, L["P"]] = V
        if self.rigid:
            q, w = Y[:, L["q"]], Y[:, L["w"]]
            qn = q / np.linalg.norm(q, axis=1)[:, None] if self.stage_normalise else q
            f = Y[:, L["f"]] if self.lag else held["fcmd"]
            wrench = f @ self.M.T  # [T, τx, τy, τz]
            thrust_dir = plants.quat_rotate_e3(qn)
            D[:, L["V"]] = -self.G + (wrench[:, 0] / su.mass)[:, None] * thrust_dir - self.K * V + F
            D[:, L["q"]] = plants.quat_rate(q, w)
            D[:, L["w"]] = (wrench[:, 1:] - np.cross(w, self.J * w)) / self.J
            if self.lag:
                D[:, L["f"]] = (held["fcmd"] - f) / su.rotor_tau
        else:
            A = Y[:, L["A"]]
            D[:, L["V"]] = (-self.G + (held["T"] / su.mass)[:, None] * plants.thrust_direction(A)
                            - self.K * V + F)
            D[:, L["A"]] = Y[:, L["Ad"]]
            D[:, L["Ad"]] = held["tau"]
        xf, xfd = Y[:, L["xf"]], Y[:, L["xfd"]]
        D[:, L["xf"]] = xfd
        D[:, L["xfd"]] = su.omega_f ** 2 * (held["Ad"] - xf) - 2.0 * su.omega_f * xfd
        if self.rbf is not None:
            D[:, L["W"]] = self.rbf.wdot(Y[:, L["W"]], held["h"], held["sz"])
        if su.planner is not None:
            xr, xrd, _ = self.reference(t)
            xi, xid = Y[:, L["xi"]], Y[:, L["xid"]]
            D[:, L["xi"]] = xid
            held_parts = {}
            for k in self.planner_held:
                for part in {"vf_a": ("on_a", "i_a"), "vf_o": ("on_o", "i_o")}.get(k, (k,)):
                    held_parts[part] = held["planner"][part]
            D[:, L["xid"]] = apf.planner_accel(self.planner, xi, xid, xi, xr, xrd, su.obstacles,
                                               held_parts)[0]
        return D


def simulate(su: Setup, duration=None, **options):
    """Run `su`; returns (records, status) with records a dict of stacked arrays
    (output samples × agents × ...), sampled every `output_every` steps from t = 0."""
    world = World(su, **options)
    L = world.L
    dt = su.dt
    n = int(round((duration if duration is not None else su.duration) / dt))
    Y = world.initial_state()
    out = {}
    status = ("completed", None)
    for k in range(n + 1):
        t = k * dt
        held, rec = world.control(t, Y, k == 0)
        if k % su.output_every == 0 or k == n:
            rec["t"] = t
            for key, v in rec.items():
                out.setdefault(key, []).append(np.copy(v))
        if k == n:
            break
        Y = rk4_step(world.deriv, t, Y, dt, held)
        if world.rigid and world.renormalise:
            q = Y[:, L["q"]]
            Y[:, L["q"]] = q / np.linalg.norm(q, axis=1)[:, None]
        if world.diverged(Y, t + dt):
            status = ("diverged", t + dt)
            break
    return {k: np.array(v) for k, v in out.items()}, status
