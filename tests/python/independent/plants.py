"""Plants: the paper's model (eq 7–10) and the rigid body of docs/scenarios.md, vectorised."""

from __future__ import annotations

import numpy as np


def thrust_direction(A):
    """R(A) e₃ for A = [φ, θ, ψ] (ZYX), eq 12 with errata 2. A: (N, 3)."""
    c, s = np.cos(A), np.sin(A)
    cf, ct, cp = c[:, 0], c[:, 1], c[:, 2]
    sf, st, sp = s[:, 0], s[:, 1], s[:, 2]
    stcf = st * cf
    d = np.empty_like(A)
    d[:, 0] = cp * stcf + sp * sf
    d[:, 1] = sp * stcf - cp * sf
    d[:, 2] = ct * cf
    return d


# --- quaternions, scalar first q = [w, x, y, z], Hamilton product, body → world -------

def quat_from_euler(A):
    """q of the ZYX rotation Rz(ψ) Ry(θ) Rx(φ). A: (N, 3) → (N, 4)."""
    h = 0.5 * A
    cf, sf = np.cos(h[:, 0]), np.sin(h[:, 0])
    ct, st = np.cos(h[:, 1]), np.sin(h[:, 1])
    cp, sp = np.cos(h[:, 2]), np.sin(h[:, 2])
    return np.column_stack([
        cp * ct * cf + sp * st * sf,
        cp * ct * sf - sp * st * cf,
        cp * st * cf + sp * ct * sf,
        sp * ct * cf - cp * st * sf,
    ])


def euler_from_quat(q):
    """[φ, θ, ψ] (ZYX) of q. q: (N, 4)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.column_stack([roll, pitch, yaw])


def quat_rotate_e3(q):
    """R(q) e₃ (third column of the rotation matrix)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.column_stack([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def quat_rate(q, w_body):
    """q̇ = ½ q ⊗ [0, ω] for body rates ω."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    p, r_, s = w_body[:, 0], w_body[:, 1], w_body[:, 2]
    return 0.5 * np.column_stack([
        -x * p - y * r_ - z * s,
        w * p + y * s - z * r_,
        w * r_ + z * p - x * s,
        w * s + x * r_ - y * p,
    ])


def euler_rate_matrix(A):
    """W(A) with ω = W Ȧ for ZYX Euler angles, and its partials for Ẇ. Returns W (N,3,3)."""
    cf, sf = np.cos(A[:, 0]), np.sin(A[:, 0])
    ct, st = np.cos(A[:, 1]), np.sin(A[:, 1])
    N = A.shape[0]
    W = np.zeros((N, 3, 3))
    W[:, 0, 0] = 1.0
    W[:, 0, 2] = -st
    W[:, 1, 1] = cf
    W[:, 1, 2] = sf * ct
    W[:, 2, 1] = -sf
    W[:, 2, 2] = cf * ct
    return W


def euler_rate_matrix_dot(A, Adot):
    cf, sf = np.cos(A[:, 0]), np.sin(A[:, 0])
    ct, st = np.cos(A[:, 1]), np.sin(A[:, 1])
    fd, td = Adot[:, 0], Adot[:, 1]
    N = A.shape[0]
    Wd = np.zeros((N, 3, 3))
    Wd[:, 0, 2] = -ct * td
    Wd[:, 1, 1] = -sf * fd
    Wd[:, 1, 2] = cf * ct * fd - sf * st * td
    Wd[:, 2, 1] = -cf * fd
    Wd[:, 2, 2] = -sf * ct * fd - cf * st * td
    return Wd


def mixer(arm, kappa, spin):
    """M with [T, τx, τy, τz] = M f for rotors at +x, +y, −x, −y (docs/scenarios.md).

    τ = Σ r_i × (f_i e₃) gives τx = Σ y_i f_i, τy = −Σ x_i f_i; the yaw reaction is
    κ f_i with sign `spin[i]` (1 and 3 against 2 and 4).
    """
    pos = np.array([[arm, 0.0], [0.0, arm], [-arm, 0.0], [0.0, -arm]])
    return np.vstack([np.ones(4), pos[:, 1], -pos[:, 0], kappa * np.asarray(spin, float)])
