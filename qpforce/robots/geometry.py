"""Collision geometry of a compiled MuJoCo model as points in the world, and the horizontal
axes of a foot (its yaw) in which its sole is boxed."""

from __future__ import annotations

import math

import mujoco
import numpy as np


def geom_points_in_world(model: mujoco.MjModel, data: mujoco.MjData, geom: int) -> np.ndarray:
    """A mesh geom's vertices, a primitive's bounding-box corners, in the world frame (after
    ``mj_forward``) [m], (k, 3)."""
    mesh = model.geom_dataid[geom]
    if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_MESH and mesh >= 0:
        start, count = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
        local = model.mesh_vert[start:start + count]
    else:
        centre, half = model.geom_aabb[geom, :3], model.geom_aabb[geom, 3:]
        local = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                          for sz in (-1, 1)]) * half + centre
    return local @ data.geom_xmat[geom].reshape(3, 3).T + data.geom_xpos[geom]


ALIGNED_YAW_RAD = 1e-3
"""A foot frame turned less than this about the vertical is taken along the world's axes [rad]
(a 0.2 m sole's box then moves by at most 0.2 mm, the draft's printed precision)."""


def sole_yaw_rad(rotation: np.ndarray) -> float:
    """The yaw [rad] in [-pi/4, pi/4] about the world z axis of a body's frame (``rotation``
    (3, 3), body to world): the heading of its most horizontal axis modulo a quarter turn (a
    sole's box has no front of its own); 0 for a frame whose axes lie along the world's
    within :data:`ALIGNED_YAW_RAD` (iCub's feet, z down, turned 4e-6 rad by its CAD). A foot
    turned toes-out at the zero posture has its own."""
    axis = max(np.asarray(rotation, dtype=float).T, key=lambda a: math.hypot(a[0], a[1]))
    quarter = 0.5 * math.pi
    yaw = math.atan2(axis[1], axis[0])
    yaw -= quarter * round(yaw / quarter)
    return 0.0 if abs(yaw) < ALIGNED_YAW_RAD else yaw


def turned_xy(points_xy: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Points (k, 2) [m] turned by ``yaw_rad`` about the z axis (a copy; the same values for
    0): ``turned_xy(p, -yaw)`` puts world points in the axes of a frame of that yaw."""
    points_xy = np.array(points_xy, dtype=float)
    if yaw_rad == 0.0:
        return points_xy
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return points_xy @ np.array([[c, s], [-s, c]])
