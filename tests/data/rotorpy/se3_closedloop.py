"""Closed-loop reference runs of RotorPy 3.0.0: its SE3Control flying its Multirotor
(aero=False, cmd_motor_speeds) for skyform's cross-check (tests/flight.rs). From rest at
the origin with the rotors at hover speed, a step to the hover point (1, 0, 0.5) m with
yaw ψ_d, control at 100 Hz (each command held for 10 ms), RK45 at rtol 1e-10 / atol 1e-12.

Usage: python3 se3_closedloop.py OUT_DIR [aero]    (after pip install rotorpy==3.0.0)
Writes OUT_DIR/se3_<vehicle>_yaw<ψ_d>.csv with columns t, x, y, z, qx, qy, qz, qw,
w1..w4 (the state after each 10 ms step), for ψ_d in {0, 0.3} rad. With `aero`: the same
step at ψ_d = 0 with the aerodynamic model on (aero=True: parasitic drag, rotor drag,
induced inflow, translational lift) in a constant wind WIND, into
OUT_DIR/se3aero_<vehicle>.csv.
"""
import copy, importlib, os, sys
import numpy as np
from rotorpy.vehicles.multirotor import Multirotor
from rotorpy.controllers.quadrotor_control import SE3Control

VEHICLES = ['crazyflie', 'hummingbird', 'px4_sihsim_quadx']
YAWS = [0.0, 0.3]
TARGET = np.array([1.0, 0.0, 0.5])
WIND = np.array([4.0, -2.0, 0.5])


def run(name, yaw, dt=0.01, steps=300, aero=False, wind=np.zeros(3)):
    p = importlib.import_module(f'rotorpy.vehicles.{name}_params').quad_params
    w_h = np.sqrt(p['mass'] * 9.81 / (4 * p['k_eta']))
    x0 = {'x': np.zeros(3), 'v': np.zeros(3), 'q': np.array([0, 0, 0, 1.0]), 'w': np.zeros(3),
          'wind': wind.copy(), 'rotor_speeds': np.full(4, w_h)}
    veh = Multirotor(p, initial_state=x0, control_abstraction='cmd_motor_speeds', aero=aero,
                     enable_ground=False,
                     integrator_kwargs={'method': 'RK45', 'rtol': 1e-10, 'atol': 1e-12})
    ctrl = SE3Control(p)
    flat = {'x': TARGET, 'x_dot': np.zeros(3), 'x_ddot': np.zeros(3), 'x_dddot': np.zeros(3),
            'x_ddddot': np.zeros(3), 'yaw': yaw, 'yaw_dot': 0.0, 'yaw_ddot': 0.0}
    s = copy.deepcopy(x0)
    rows = []
    for k in range(steps):
        t = k * dt
        u = ctrl.update(t, s, flat)
        s = veh.step(s, u, dt)
        rows.append(np.concatenate([[t + dt], s['x'], s['q'], s['rotor_speeds']]))
    return np.array(rows)


if __name__ == '__main__':
    out = sys.argv[1] if len(sys.argv) > 1 else '.'
    os.makedirs(out, exist_ok=True)
    if len(sys.argv) > 2 and sys.argv[2] == 'aero':
        for name in VEHICLES:
            np.savetxt(os.path.join(out, f'se3aero_{name}.csv'),
                       run(name, 0.0, aero=True, wind=WIND),
                       delimiter=',', header='t,x,y,z,qx,qy,qz,qw,w1,w2,w3,w4',
                       comments='', fmt='%.17g')
        sys.exit(0)
    for name in VEHICLES:
        for yaw in YAWS:
            np.savetxt(os.path.join(out, f'se3_{name}_yaw{yaw}.csv'), run(name, yaw),
                       delimiter=',', header='t,x,y,z,qx,qy,qz,qw,w1,w2,w3,w4',
                       comments='', fmt='%.17g')
