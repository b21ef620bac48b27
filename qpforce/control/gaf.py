"""Desired gross applied force (GAF), Sec. III-A/C and eq. 23.

With F the total contact force ON the robot (F = -f_P) the CoM obeys m c'' = m g + F (eq. 5),
so gravity compensation (eq. 13) plus the CoM PD (eq. 23) reads

    F = m (0, 0, 9.81) + f_u,   f_u = -K_PC (c - c_ref) - K_DC (c' - c'_ref)  [+ m c''_ref]

where the feed-forward m c''_ref is optional (off in the paper-pure configuration).
Floating-point forces f_F (eq. 14) are compensated by F <- F + sum f_F (eq. 15 with the sign
made consistent for forces on the robot).
"""

from __future__ import annotations

import numpy as np

GRAVITY_MPS2 = 9.81


def _three(value) -> list[float]:
    """A 3-vector (or a scalar for every axis) as Python floats."""
    if isinstance(value, np.ndarray) and value.shape == (3,):
        return value.tolist()
    return np.broadcast_to(np.asarray(value, dtype=float), (3,)).tolist()


def com_pd_force(com: np.ndarray, com_velocity: np.ndarray, com_ref: np.ndarray,
                 com_velocity_ref: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """f_u of eq. 23 [N], world frame: -K_P (c - c_ref) - K_D (c' - c'_ref) per axis (in
    Python floats: the same IEEE operations as numpy's elementwise ones, so its result)."""
    c, r, v, w = _three(com), _three(com_ref), _three(com_velocity), _three(com_velocity_ref)
    p, d = _three(kp), _three(kd)
    return np.array([(-p[0]) * (c[0] - r[0]) - d[0] * (v[0] - w[0]),
                     (-p[1]) * (c[1] - r[1]) - d[1] * (v[1] - w[1]),
                     (-p[2]) * (c[2] - r[2]) - d[2] * (v[2] - w[2])])


def desired_contact_force(mass_kg: float, f_u: np.ndarray, com_acceleration_ref: np.ndarray | None,
                          floating_forces_sum: np.ndarray | None,
                          min_normal_force_N: float) -> np.ndarray:
    """Total contact force on the robot F (eq. 13, 15) [N], F_z bounded below (Sec. V-B)
    (in Python floats: numpy's elementwise operations, so its result)."""
    fx, fy, fz = _three(f_u)
    fz += mass_kg * GRAVITY_MPS2
    if com_acceleration_ref is not None:
        ax, ay, az = _three(com_acceleration_ref)
        fx, fy, fz = fx + mass_kg * ax, fy + mass_kg * ay, fz + mass_kg * az
    if floating_forces_sum is not None:
        sx, sy, sz = _three(floating_forces_sum)
        fx, fy, fz = fx + sx, fy + sy, fz + sz
    if fz < min_normal_force_N:
        fz = float(min_normal_force_N)
    return np.array([fx, fy, fz])
