"""Throughput of RotorPy (https://github.com/spencerfolk/rotorpy), a Python quadrotor
simulator, for comparison with skyform (docs/performance.md).

One step = the SE3 controller's update + one `Multirotor.step` (scipy `solve_ivp`, RK45)
of the rigid body with rotor dynamics, at dt = 1 ms, on a circular trajectory — comparable
work per step to skyform's rigid-body benchmark (controller + rotor allocation + one
integration step). Run: `python3 benches/python/rotorpy_loop.py [steps] [dt]` in an
environment with `pip install rotorpy` (3.0.0 measured). Prints steps per second.
"""

import sys
import time

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
from rotorpy.vehicles.crazyflie_params import quad_params
from rotorpy.vehicles.multirotor import Multirotor


def main(steps: int = 2000, dt: float = 1e-3) -> None:
    vehicle = Multirotor(quad_params)
    controller = SE3Control(quad_params)
    traj = ThreeDCircularTraj(radius=np.array([1.0, 1.0, 0.0]))
    state = {k: np.array(v, dtype=float) for k, v in vehicle.initial_state.items()}
    state["x"] = traj.update(0.0)["x"]
    start = time.perf_counter()
    for k in range(steps):
        t = k * dt
        control = controller.update(t, state, traj.update(t))
        state = vehicle.step(state, control, dt)
    wall = time.perf_counter() - start
    err = np.linalg.norm(state["x"] - traj.update(steps * dt)["x"])
    print(f"{steps / wall:.0f} steps/s ({steps} steps in {wall:.3f} s; final position error {err:.3g} m)")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 2000, float(args[1]) if len(args) > 1 else 1e-3)
