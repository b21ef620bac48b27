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
from numba import njit, types

from .attitude import pd_moment

GRAVITY_MPS2 = 9.81


@njit(cache=True)
def com_pd_force(com: np.ndarray, com_velocity: np.ndarray, com_ref: np.ndarray,
                 com_velocity_ref: np.ndarray, kp: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """f_u of eq. 23 [N], world frame."""
    return -kp * (com - com_ref) - kd * (com_velocity - com_velocity_ref)


@njit(cache=True)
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


WRENCH_BASE, WRENCH_COM_PD, WRENCH_TORSO, WRENCH_FEEDFORWARD, WRENCH_FLOATING = 1, 2, 4, 8, 16
"""The terms :func:`desired_wrench_into` includes (bits of its ``terms``)."""


_RO1 = types.Array(types.float64, 1, "A", readonly=True)
_RO2 = types.Array(types.float64, 2, "A", readonly=True)
_W1 = types.Array(types.float64, 1, "C")


@njit(types.void(types.int64, _RO2, _RO1, _RO1, _RO1, _RO1, _RO1, _RO1, _RO1, _RO1, _RO1, _RO1,
                 _RO2, types.Array(types.int64, 1, "A", readonly=True), _RO1, _RO1, _RO1, _RO1,
                 types.float64, types.float64, _W1, _W1, _W1), cache=True)
def desired_wrench_into(terms: int, gains: np.ndarray, com: np.ndarray,
                        com_velocity: np.ndarray, base_angular_velocity: np.ndarray,
                        torso_angular_velocity: np.ndarray, com_ref: np.ndarray,
                        com_velocity_ref: np.ndarray, com_acceleration_ref: np.ndarray,
                        torso_angular_velocity_ref: np.ndarray, base_error: np.ndarray,
                        torso_error: np.ndarray, torso_jacobian: np.ndarray,
                        torso_v_indices: np.ndarray, f_integral: np.ndarray,
                        floating_force: np.ndarray, floating_moment: np.ndarray,
                        floating_torques: np.ndarray, mass_kg: float, min_normal_force_N: float,
                        force: np.ndarray, moment: np.ndarray, tau_a: np.ndarray) -> None:
    """A tick's desired wrench into ``force`` (eqs. 13, 15, 23) [N], ``moment`` about the CoM
    (eqs. 19-20 and the base attitude) [N m] and ``tau_a`` (eq. 24 and the floating points'
    torques) [N m], world frame, in one compiled call.

    ``gains`` (6, 3): -K_P and K_D of the base attitude, K_P and K_D of the CoM, -K_P and K_D
    of the torso. ``base_error``, ``torso_error``: the attitude errors (rotation vectors). An
    empty ``f_integral``: no integral term; ``floating_*``: the floating points' sums (used
    with ``WRENCH_FLOATING``). The operations and their order are those of the numpy
    expressions (:func:`pd_moment`, :func:`com_pd_force`, :func:`desired_contact_force`,
    the torso's Jacobian product through BLAS), so the results are the same bits. One
    compiled signature (read-only arrays of any layout), so that shared read-only
    references do not compile variants."""
    for v in (com, com_velocity, base_angular_velocity, torso_angular_velocity, com_ref,
              com_velocity_ref, com_acceleration_ref, torso_angular_velocity_ref, base_error,
              torso_error):
        if v.shape[0] != 3:
            raise ValueError("desired_wrench_into: every vector must have 3 entries")
    if terms & WRENCH_BASE:
        moment[:] = pd_moment(gains[0], base_error, gains[1], base_angular_velocity)
    else:
        moment[:] = 0.0
    if terms & WRENCH_COM_PD:
        f_u = com_pd_force(com, com_velocity, com_ref, com_velocity_ref, gains[2], gains[3])
    else:
        f_u = np.zeros(3)
    if f_integral.shape[0]:
        f_u = f_u + f_integral
    tau_a[:] = 0.0
    if terms & WRENCH_TORSO and torso_v_indices.shape[0]:
        m_t = pd_moment(gains[4], torso_error, gains[5],
                        torso_angular_velocity - torso_angular_velocity_ref)
        # the columns gathered as numpy's J[:, idx] lays them out (Fortran order), so that
        # BLAS takes the same path: a matrix-vector product, or for one column numpy's dot
        columns = np.empty((torso_v_indices.shape[0], 3))
        for k in range(torso_v_indices.shape[0]):
            for i in range(3):
                columns[k, i] = torso_jacobian[i, torso_v_indices[k]]
        if torso_v_indices.shape[0] == 1:
            tau_a[torso_v_indices[0] - 6] = np.dot(m_t, columns[0])
        else:
            tau_a[torso_v_indices - 6] = np.dot(m_t, columns.T)
    floating = terms & WRENCH_FLOATING
    if floating:
        moment[:] = moment + floating_moment
        tau_a += floating_torques
    if terms & WRENCH_FEEDFORWARD:
        if floating:
            force[:] = desired_contact_force(mass_kg, f_u, com_acceleration_ref,
                                             floating_force, min_normal_force_N)
        else:
            force[:] = desired_contact_force(mass_kg, f_u, com_acceleration_ref, None,
                                             min_normal_force_N)
    elif floating:
        force[:] = desired_contact_force(mass_kg, f_u, None, floating_force, min_normal_force_N)
    else:
        force[:] = desired_contact_force(mass_kg, f_u, None, None, min_normal_force_N)
