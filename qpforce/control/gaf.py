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


def com_pd_force(com: np.ndarray, com_velocity: np.ndarray, com_ref: np.ndarray,
                 com_velocity_ref: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """f_u of eq. 23 [N], world frame."""
    return -kp * (com - com_ref) - kd * (com_velocity - com_velocity_ref)


def desired_contact_force(mass_kg: float, f_u: np.ndarray, com_acceleration_ref: np.ndarray | None,
                          floating_forces_sum: np.ndarray | None,
                          min_normal_force_N: float) -> np.ndarray:
    """Total contact force on the robot F (eq. 13, 15) [N], F_z bounded below (Sec. V-B)."""
    force = f_u.copy()
    force[2] += mass_kg * GRAVITY_MPS2
    if com_acceleration_ref is not None:
        force += mass_kg * com_acceleration_ref
    if floating_forces_sum is not None:
        force += floating_forces_sum
    if force[2] < min_normal_force_N:
        force[2] = min_normal_force_N
    return force
