"""Desired ZMP on the line of action of the contact wrench, truncated to the support.

For a wrench (F, M about the CoM c) on a horizontal contact plane at height z_g the ZMP is
p_x = c_x - (h F_x + M_y) / F_z, p_y = c_y - (h F_y - M_x) / F_z with h = c_z - z_g
(M = 0: the line of action of F through the CoM, footnote 2). When p leaves the support
polygon it is projected onto it and F_xy is recomputed so that the wrench passes through the
truncated ZMP (Sec. V-B: "GAF f_u is then truncated accordingly"), keeping F_z and M.
"""

from __future__ import annotations

import numpy as np

from ..solvers.problem import zmp_of_wrench
from ..solvers.support import SupportPolygon

__all__ = ["horizontal_force_through", "truncate_to_support", "zmp_of_wrench"]


def horizontal_force_through(com: np.ndarray, force_z: float, moment: np.ndarray,
                             zmp_xy: np.ndarray, ground_height_m: float) -> np.ndarray:
    """F_xy [N] that puts the ZMP of (F, M) at ``zmp_xy`` (inverse of :func:`zmp_of_wrench`)."""
    h = com[2] - ground_height_m
    return np.array([((com[0] - zmp_xy[0]) * force_z - moment[1]) / h,
                     ((com[1] - zmp_xy[1]) * force_z + moment[0]) / h])


def truncate_to_support(com: np.ndarray, force: np.ndarray, moment: np.ndarray,
                        polygon: SupportPolygon, ground_height_m: float
                        ) -> tuple[np.ndarray, np.ndarray, bool]:
    """(zmp_xy, force adjusted, truncated?) with the ZMP inside ``polygon``."""
    zmp = zmp_of_wrench(com, force, moment, ground_height_m)
    if polygon.contains(zmp, tol=0.0):
        return zmp, force, False
    zmp = polygon.project(zmp)
    out = force.copy()
    out[:2] = horizontal_force_through(com, force[2], moment, zmp, ground_height_m)
    return zmp, out, True
