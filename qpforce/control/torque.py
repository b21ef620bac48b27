"""Jacobian-transpose torque layer, eq. 12 with signs made consistent (docs/design.md).

    tau = -sum_j J_Sj^T f_j - D q' + tau_a,   J_Sj = d(p_j - c)/dq  (joint columns only)

f_j are the commanded contact forces ON the robot (world, N), J_Sj the contact point's
world-aligned Jacobian minus the CoM Jacobian. Gravity compensation comes out of this map
when sum_j f_j = m g (eq. 13): no g(q) is computed. D is the joint-wise damping.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..errors import ConfigError
from ..solvers.vectors import EMPTY


@njit(cache=True)
def torques_into(site_jacobians: np.ndarray, com_jacobian: np.ndarray,
                 forces_in_world: np.ndarray, joint_velocities: np.ndarray,
                 damping_Nms: np.ndarray, tau_a: np.ndarray, limits_Nm: np.ndarray,
                 clip: bool, generalized: np.ndarray, tau: np.ndarray) -> bool:
    """Eq. 12 into ``tau`` (n_joints,): tau = (J_C^T sum_j f_j - sum_j J_pj^T f_j)[6:]
    - D q' + tau_a, clipped to +-``limits_Nm`` if ``clip``; returns whether a torque was
    clipped. C-contiguous arrays; ``generalized`` (nv,) is scratch.

    The same floating-point operations in the same order as the numpy expression
    ``J_C.T @ forces.sum(axis=0) - J_stacked.T @ forces.ravel()`` (the sum over the points
    row by row, both products through BLAS as numpy's), so the same bits (tests compare
    with that expression)."""
    alpha = forces_in_world.shape[0]
    if alpha:
        fsum = forces_in_world[0].copy()
        for j in range(1, alpha):
            for i in range(3):
                fsum[i] = fsum[i] + forces_in_world[j, i]
        generalized[:] = np.dot(com_jacobian.T, fsum)
        stacked = site_jacobians.reshape(3 * alpha, com_jacobian.shape[1])
        generalized -= np.dot(stacked.T, forces_in_world.reshape(3 * alpha))
    else:
        generalized[:] = 0.0
    saturated = False
    offset = generalized.shape[0] - tau.shape[0]
    for i in range(tau.shape[0]):
        x = generalized[offset + i]
        x -= damping_Nms[i] * joint_velocities[i]
        if tau_a.shape[0]:
            x += tau_a[i]
        if clip:
            if x > limits_Nm[i]:
                x = limits_Nm[i]
                saturated = True
            elif x < -limits_Nm[i]:
                x = -limits_Nm[i]
                saturated = True
        tau[i] = x
    return saturated


class TorqueLayer:
    """Maps contact forces to joint torques (eq. 12); preallocated, one call per tick."""

    def __init__(self, damping_Nms: np.ndarray, torque_limits_Nm: np.ndarray, nv: int):
        self.damping_Nms = np.asarray(damping_Nms, dtype=float)
        self.torque_limits_Nm = np.asarray(torque_limits_Nm, dtype=float)
        self._generalized = np.zeros(nv)
        self._nv = nv
        if self.damping_Nms.shape != (nv - 6,) or self.torque_limits_Nm.shape != (nv - 6,):
            raise ConfigError(f"torque layer: damping and torque limits of nv - 6 = {nv - 6} "
                              f"joints expected, got {self.damping_Nms.shape} and "
                              f"{self.torque_limits_Nm.shape}")
        self.saturated = 0
        one = np.zeros(1)  # compiled (or loaded) before the first tick
        torques_into(np.zeros((1, 3, nv)), np.zeros((3, nv)), np.zeros((1, 3)), one, one, one,
                     one, True, np.zeros(nv), one)

    def contact_torques(self, site_jacobians: np.ndarray, com_jacobian: np.ndarray,
                        forces_in_world: np.ndarray) -> np.ndarray:
        """-sum_j J_Sj^T f_j over the joint columns (n_joints,) [N m].

        ``site_jacobians``: (alpha, 3, nv) of the active points; ``forces_in_world``: (alpha, 3).
        """
        tau = np.empty_like(self.damping_Nms)
        torques_into(*_checked(site_jacobians, com_jacobian, forces_in_world, self._nv),
                     np.zeros_like(tau), np.zeros_like(tau), EMPTY, self.torque_limits_Nm,
                     False, self._generalized, tau)
        return tau

    def torques(self, site_jacobians: np.ndarray, com_jacobian: np.ndarray,
                forces_in_world: np.ndarray, joint_velocities: np.ndarray,
                tau_a: np.ndarray | None = None, clip: bool = True) -> np.ndarray:
        """Eq. 12: contact torques - D q' + tau_a, clipped to the actuator limits (one
        compiled call, :func:`torques_into`)."""
        tau = np.empty_like(self.damping_Nms)
        n = tau.shape[0]
        joint_velocities = np.ascontiguousarray(joint_velocities, dtype=float)
        if tau_a is not None:
            tau_a = np.ascontiguousarray(tau_a, dtype=float)
        if joint_velocities.shape != (n,) or (tau_a is not None and tau_a.shape != (n,)):
            raise ConfigError(f"torque layer: joint velocities and tau_a of {n} joints "
                              f"expected, got {joint_velocities.shape} and "
                              f"{None if tau_a is None else tau_a.shape}")
        if torques_into(*_checked(site_jacobians, com_jacobian, forces_in_world, self._nv),
                        joint_velocities, self.damping_Nms, EMPTY if tau_a is None else tau_a,
                        self.torque_limits_Nm, clip, self._generalized, tau):
            self.saturated += 1
        return tau




def _checked(site_jacobians: np.ndarray, com_jacobian: np.ndarray, forces_in_world: np.ndarray,
             nv: int) -> tuple[np.ndarray, ...]:
    """The torque layer's inputs as C-contiguous floats (no copy when they are), their
    shapes checked (the compiled layer does not check its indices)."""
    c = np.ascontiguousarray
    jac, com_jac, forces = (c(site_jacobians, dtype=float), c(com_jacobian, dtype=float),
                            c(forces_in_world, dtype=float))
    alpha = forces.shape[0] if forces.ndim == 2 else -1
    if forces.shape != (alpha, 3) or jac.shape != (alpha, 3, nv) or com_jac.shape != (3, nv):
        raise ConfigError(f"torque layer: forces (alpha, 3), site Jacobians (alpha, 3, {nv}) "
                          f"and the CoM Jacobian (3, {nv}) expected, got {forces.shape}, "
                          f"{jac.shape}, {com_jac.shape}")
    return jac, com_jac, forces
