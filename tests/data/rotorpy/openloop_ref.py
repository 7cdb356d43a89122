"""Open-loop reference runs of RotorPy 3.0.0's Multirotor (aero=False, no controller) for
skyform's cross-check (tests/flight.rs). Adapted from the project's first open-loop reference script
(the same command sequence, extended from 1 s to 2 s with a descent and a yaw reversal).

Usage: python3 openloop_ref.py [OUT_DIR] [rtol atol]    (after pip install rotorpy==3.0.0)
Writes OUT_DIR/openloop_<vehicle>.csv with columns t, x, y, z, vx, vy, vz, qx, qy, qz, qw,
wx, wy, wz, yaw, pitch, roll, w1..w4 (state after each 10 ms step).
"""
import copy, importlib, os, sys
import numpy as np
from scipy.spatial.transform import Rotation
from rotorpy.vehicles.multirotor import Multirotor

VEHICLES = ['crazyflie', 'hummingbird', 'px4_sihsim_quadx']


def cmd_seq(t, w_h, dirs, pos):
    """Held rotor-speed command at step start t: hover, ±τx pulses, +τz, climb, then
    τy pulse, −τz and a descent (the last three beyond the shared 1-s file)."""
    y = np.array([pos[k][1] for k in pos]); x = np.array([pos[k][0] for k in pos])
    roll = np.sign(y); pitch = -np.sign(x); yaw = np.sign(dirs)
    if t < 0.2 - 1e-9: return np.full(4, w_h)
    if t < 0.3 - 1e-9: return w_h * (1 + 0.005 * roll)      # +tau_x
    if t < 0.4 - 1e-9: return w_h * (1 - 0.005 * roll)      # -tau_x
    if t < 0.6 - 1e-9: return w_h * (1 + 0.01 * yaw)        # +tau_z
    if t < 1.0 - 1e-9: return np.full(4, 1.03 * w_h)        # climb
    if t < 1.1 - 1e-9: return w_h * (1 + 0.004 * pitch)     # +tau_y
    if t < 1.4 - 1e-9: return w_h * (1 - 0.01 * yaw)        # -tau_z
    return np.full(4, 0.98 * w_h)                           # descend


def run(name, dt=0.01, steps=200, rtol=1e-10, atol=1e-12):
    p = importlib.import_module(f'rotorpy.vehicles.{name}_params').quad_params
    w_h = np.sqrt(p['mass'] * 9.81 / (4 * p['k_eta']))
    x0 = {'x': np.zeros(3), 'v': np.zeros(3), 'q': np.array([0, 0, 0, 1.0]), 'w': np.zeros(3),
          'wind': np.zeros(3), 'rotor_speeds': np.full(4, w_h)}
    veh = Multirotor(p, initial_state=x0, control_abstraction='cmd_motor_speeds', aero=False,
                     enable_ground=False, integrator_kwargs={'method': 'RK45', 'rtol': rtol, 'atol': atol})
    s = copy.deepcopy(x0); rows = []
    for k in range(steps):
        t = k * dt
        s = veh.step(s, {'cmd_motor_speeds': cmd_seq(t, w_h, p['rotor_directions'], p['rotor_pos'])}, dt)
        ypr = Rotation.from_quat(s['q']).as_euler('ZYX')
        rows.append(np.concatenate([[t + dt], s['x'], s['v'], s['q'], s['w'], ypr, s['rotor_speeds']]))
    return np.array(rows)


if __name__ == '__main__':
    out = sys.argv[1] if len(sys.argv) > 1 else '.'
    tol = dict(rtol=float(sys.argv[2]), atol=float(sys.argv[3])) if len(sys.argv) > 3 else {}
    os.makedirs(out, exist_ok=True)
    for name in VEHICLES:
        np.savetxt(os.path.join(out, f'openloop_{name}.csv'), run(name, **tol), delimiter=',',
                   header='t,x,y,z,vx,vy,vz,qx,qy,qz,qw,wx,wy,wz,yaw,pitch,roll,w1,w2,w3,w4',
                   comments='', fmt='%.17g')
