"""Collision geometry of a compiled MuJoCo model as points in the world."""

from __future__ import annotations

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
