"""Jacobian-transpose torque layer, eq. 12 with signs made consistent (docs/design.md).

    tau = -sum_j J_Sj^T f_j - D q' + tau_a,   J_Sj = d(p_j - c)/dq  (joint columns only)

f_j are the commanded contact forces ON the robot (world, N), J_Sj the contact point's
world-aligned Jacobian minus the CoM Jacobian. Gravity compensation comes out of this map
when sum_j f_j = m g (eq. 13): no g(q) is computed. D is the joint-wise damping.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def clip_in_place(tau: np.ndarray, limits: np.ndarray) -> bool:
    """tau clipped to [-limits, limits] in place (as ``np.clip``; NaN left as it is);
    returns whether any entry was beyond its limit."""
    saturated = False
    for i in range(tau.shape[0]):
        if tau[i] > limits[i]:
            tau[i] = limits[i]
            saturated = True
        elif tau[i] < -limits[i]:
            tau[i] = -limits[i]
            saturated = True
    return saturated


class TorqueLayer:
    """Maps contact forces to joint torques (eq. 12); preallocated, one call per tick."""

    def __init__(self, damping_Nms: np.ndarray, torque_limits_Nm: np.ndarray, nv: int):
        self.damping_Nms = np.asarray(damping_Nms, dtype=float)
        self.torque_limits_Nm = np.asarray(torque_limits_Nm, dtype=float)
        self._generalized = np.zeros(nv)
        self.saturated = 0
        clip_in_place(np.zeros(1), np.ones(1))  # compiled (or loaded) before the first tick

    def contact_torques(self, site_jacobians: np.ndarray, com_jacobian: np.ndarray,
                        forces_in_world: np.ndarray) -> np.ndarray:
        """-sum_j J_Sj^T f_j over the joint columns (n_joints,) [N m].

        ``site_jacobians``: (alpha, 3, nv) of the active points; ``forces_in_world``: (alpha, 3).
        """
        alpha = forces_in_world.shape[0]
        stacked = site_jacobians.reshape(3 * alpha, -1)
        g = self._generalized
        np.dot(com_jacobian.T, np.add.reduce(forces_in_world, axis=0), out=g)  # = .sum(axis=0)
        g -= stacked.T @ forces_in_world.reshape(-1)
        return g[6:].copy()

    def torques(self, site_jacobians: np.ndarray, com_jacobian: np.ndarray,
                forces_in_world: np.ndarray, joint_velocities: np.ndarray,
                tau_a: np.ndarray | None = None, clip: bool = True) -> np.ndarray:
        """Eq. 12: contact torques - D q' + tau_a, clipped to the actuator limits."""
        tau = self.contact_torques(site_jacobians, com_jacobian, forces_in_world) \
            if forces_in_world.shape[0] else np.zeros_like(self.damping_Nms)
        tau -= self.damping_Nms * joint_velocities
        if tau_a is not None:
            tau += tau_a
        if clip and clip_in_place(tau, self.torque_limits_Nm):
            self.saturated += 1
        return tau
