"""Desired ZMP on the line of action of the contact wrench, truncated to the support.

For a wrench (F, M about the CoM c) on a horizontal contact plane at height z_g the ZMP is
p_x = c_x - (h F_x + M_y) / F_z, p_y = c_y - (h F_y - M_x) / F_z with h = c_z - z_g
(M = 0: the line of action of F through the CoM, footnote 2). When p leaves the support
polygon it is projected onto it and F_xy is recomputed so that the wrench passes through the
truncated ZMP (Sec. V-B: "GAF f_u is then truncated accordingly"), keeping F_z and M.
That takes a lever arm: F_xy moves the ZMP by d = |F_xy| h / F_z, so with the CoM on the
contact plane (h = 0) no F_xy does, and with |h| below ``MIN_LEVER_ARM_M`` (1 cm) the F_xy
that does is many times F_z, beyond any floor's friction. Both are the plane's case (an
``InvalidProblemError``, or with ``keep_force_on_plane`` the ZMP projected and F kept).

The yaw moment is bounded alike (:func:`bound_yaw_moment`): by the torsional friction the
support can give about the ZMP, mu F_z rho (rho the points' mean distance from the ZMP).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import ConfigError, InvalidProblemError
from ..solvers.kernels import project_into
from ..solvers.problem import MIN_LEVER_ARM_M, require_normal_force, zmp_into, zmp_of_wrench
from ..solvers.support import SupportPolygon
from ..solvers.vectors import floats, vector3

__all__ = ["MIN_LEVER_ARM_M", "bound_yaw_moment", "horizontal_force_through", "no_lever_arm",
           "torsional_friction_limit", "truncate_to_support", "zmp_of_wrench"]


def horizontal_force_through(com: np.ndarray, force_z: float, moment: np.ndarray,
                             zmp_xy: np.ndarray, ground_height_m: float) -> np.ndarray:
    """F_xy [N] that puts the ZMP of (F, M) at ``zmp_xy`` (inverse of :func:`zmp_of_wrench`)."""
    (cx, cy, cz), (zx, zy), (mx, my) = floats(com, 3), floats(zmp_xy, 2), floats(moment, 2)
    fz = float(force_z)
    h = cz - ground_height_m
    if h == 0.0:  # the CoM on the contact plane: numpy's inf or NaN (with its warning)
        h = np.float64(h)
    # Python floats: the same IEEE operations as on numpy's scalars, without their overhead
    return np.array([((cx - zx) * fz - my) / h, ((cy - zy) * fz + mx) / h])


@njit(cache=True)
def zmp_inside_into(com: np.ndarray, force: np.ndarray, moment: np.ndarray,
                    ground_height_m: float, normals: np.ndarray, offsets: np.ndarray,
                    zmp_out: np.ndarray) -> bool:
    """The ZMP of (F, M about the CoM) into ``zmp_out`` (:func:`zmp_of_wrench`) and whether
    it is in every half-plane n . p - offset >= 0 of a polygon (``SupportPolygon.
    halfplanes``), with the operations of :meth:`SupportPolygon.contains`."""
    zmp_into(com, force, moment, ground_height_m, zmp_out)
    px, py = zmp_out[0], zmp_out[1]
    for i in range(offsets.shape[0]):
        if not normals[i, 0] * px + normals[i, 1] * py - offsets[i] >= 0.0:  # or NaN
            return False
    return True


TRUNCATE_INSIDE, TRUNCATE_PROJECTED, TRUNCATE_ON_PLANE = 0, 1, 2
"""What :func:`truncate_into` did: the ZMP inside (or on the boundary), projected, or (the CoM
on the contact plane, :func:`no_lever_arm`) left to the caller."""


@njit(cache=True)
def no_lever_arm(com: np.ndarray, force: np.ndarray, moment: np.ndarray, zmp_x: float,
                 zmp_y: float, lever_arm_m: float) -> bool:
    """Whether F_xy has no lever arm to put the ZMP of (F, M about the CoM) at (``zmp_x``,
    ``zmp_y``) [m] (:func:`horizontal_force_through`) for finite numerators (c_xy - zmp)
    F_z -+ M: the CoM on the contact plane or within ``MIN_LEVER_ARM_M`` of it (|h| =
    |``lever_arm_m``| < 0.01 m, where F_xy would be many times F_z), or F_xy overflowing.
    False for a NaN or inf input (the caller's to handle)."""
    nx = (com[0] - zmp_x) * force[2] - moment[1]
    ny = (com[1] - zmp_y) * force[2] + moment[0]
    if not (math.isfinite(nx) and math.isfinite(ny) and math.isfinite(lever_arm_m)):
        return False
    if abs(lever_arm_m) < MIN_LEVER_ARM_M:
        return True
    return math.isinf(nx / lever_arm_m) or math.isinf(ny / lever_arm_m)


@njit(cache=True)
def truncate_into(com: np.ndarray, force: np.ndarray, moment: np.ndarray,
                  ground_height_m: float, vertices: np.ndarray, edges: np.ndarray,
                  normals: np.ndarray, offsets: np.ndarray, zmp_out: np.ndarray,
                  force_out: np.ndarray) -> int:
    """:func:`truncate_to_support` for a polygon (k >= 3, ``SupportPolygon.
    projection_arrays``) in one compiled call, with its operations: the ZMP into
    ``zmp_out``; inside every half-plane (or projected onto itself): TRUNCATE_INSIDE.
    Otherwise the projection (:func:`~qpforce.solvers.kernels.project_into`) into
    ``zmp_out`` and F with F_xy through it (:func:`horizontal_force_through`) into
    ``force_out``: TRUNCATE_PROJECTED; with the CoM on or near the contact plane
    (:func:`no_lever_arm`, or h = 0 with a NaN or inf elsewhere) TRUNCATE_ON_PLANE,
    ``zmp_out`` the ZMP and ``force_out`` unwritten."""
    if zmp_inside_into(com, force, moment, ground_height_m, normals, offsets, zmp_out):
        return TRUNCATE_INSIDE
    px, py = zmp_out[0], zmp_out[1]
    h = com[2] - ground_height_m
    projected = np.empty(2)
    project_into(vertices, edges, normals, offsets, px, py, projected)
    qx, qy = projected[0], projected[1]
    dx, dy = qx - px, qy - py
    if math.sqrt(dx * dx + dy * dy) <= 0.0:  # on the boundary: SupportPolygon.contains(tol=0)
        return TRUNCATE_INSIDE
    if h == 0.0 or no_lever_arm(com, force, moment, qx, qy, h):
        return TRUNCATE_ON_PLANE
    zmp_out[0], zmp_out[1] = qx, qy
    fz = force[2]
    force_out[0] = ((com[0] - qx) * fz - moment[1]) / h
    force_out[1] = ((com[1] - qy) * fz + moment[0]) / h
    force_out[2] = fz
    return TRUNCATE_PROJECTED


def truncate_to_support(com: np.ndarray, force: np.ndarray, moment: np.ndarray,
                        polygon: SupportPolygon, ground_height_m: float, *,
                        keep_force_on_plane: bool = False
                        ) -> tuple[np.ndarray, np.ndarray, bool]:
    """(zmp_xy [m], force adjusted [N], truncated?) with the ZMP inside ``polygon``, world
    frame: footnote 2, the ZMP projected onto the polygon and F_xy through it, F_z and M
    (about the CoM) kept: F_xy = ((c - zmp)_xy F_z -+ M_yx) / h [N] with the lever arm
    h = c_z - ``ground_height_m`` [m]. With the CoM on the contact plane or within
    ``MIN_LEVER_ARM_M`` (1 cm) of it (:func:`no_lever_arm`) no finite F_xy, or none within
    a floor's friction, puts the ZMP in the support: an ``InvalidProblemError``; with
    ``keep_force_on_plane`` the ZMP
    projected and F returned as it is instead (the moment about the CoM is then the one of
    F through that ZMP, not M). A NaN or inf input passes through to the result."""
    com, force, moment = (vector3(com, "the CoM"), vector3(force, "the contact force"),
                          vector3(moment, "the contact moment"))
    require_normal_force(force, "truncate_to_support")
    if not isinstance(polygon, SupportPolygon):
        raise InvalidProblemError(f"truncate_to_support: the support must be a SupportPolygon "
                                  f"(SupportPolygon.from_points(points)), got "
                                  f"{type(polygon).__name__}")
    if keep_force_on_plane is not True and keep_force_on_plane is not False:
        raise InvalidProblemError(f"truncate_to_support: keep_force_on_plane must be True or "
                                  f"False, got {keep_force_on_plane!r}")
    if polygon.halfplanes is not None:  # the whole truncation in one compiled call
        zmp, out = np.empty(2), np.empty(3)
        done = truncate_into(com, force, moment, float(ground_height_m),
                             *polygon.projection_arrays, zmp, out)
        if done == TRUNCATE_INSIDE:
            return zmp, force, False
        if done == TRUNCATE_PROJECTED:
            return zmp, out, True
    else:
        zmp = zmp_of_wrench(com, force, moment, ground_height_m)
    projected = polygon.project(zmp)
    (qx, qy), (px, py) = projected.tolist(), zmp.tolist()
    dx, dy = qx - px, qy - py
    if math.sqrt(dx * dx + dy * dy) <= 0.0:  # on the boundary: SupportPolygon.contains(tol=0)
        return zmp, force, False
    h = float(com[2]) - float(ground_height_m)
    if no_lever_arm(com, force, moment, qx, qy, h):
        if keep_force_on_plane:
            return projected, force, True
        near = f", |h| < MIN_LEVER_ARM_M = {MIN_LEVER_ARM_M:g} m" \
            if abs(h) < MIN_LEVER_ARM_M else ""
        raise InvalidProblemError(
            f"truncate_to_support: the CoM is on the contact plane (c_z - z_g = {h:.3g} m"
            f"{near}): F_xy has no lever arm to move "
            f"the ZMP from ({px:.6g}, {py:.6g}) m to the support's nearest point "
            f"({qx:.6g}, {qy:.6g}) m, no horizontal force within a floor's friction does; "
            f"give a CoM at least {MIN_LEVER_ARM_M:g} m off the plane, or "
            f"keep_force_on_plane=True to keep the force with the ZMP projected")
    out = force.copy()
    out[:2] = horizontal_force_through(com, force[2], moment, projected, ground_height_m)
    return projected, out, True


def torsional_friction_limit(points: np.ndarray, zmp_xy: np.ndarray, force_z_N: float,
                             mu: float) -> float:
    """mu F_z rho [N m], rho = mean_i |p_i,xy - zmp_xy| [m]: the yaw moment about the ZMP that
    friction gives with F_z spread evenly over the points, each tangential force mu f_z,i
    perpendicular to its lever (sum_i mu f_z,i r_i). Zero for F_z <= 0 or mu = 0."""
    if not len(points):
        raise InvalidProblemError("torsional_friction_limit: no contact points (a support "
                                  "needs at least one)")
    if force_z_N <= 0.0 or mu <= 0.0:
        return 0.0
    zx, zy = float(zmp_xy[0]), float(zmp_xy[1])
    rho = 0.0
    for x, y, _ in points.tolist():
        rho += math.hypot(x - zx, y - zy)
    return mu * float(force_z_N) * rho / len(points)


def bound_yaw_moment(moment_z_Nm: float, points: np.ndarray, zmp_xy: np.ndarray,
                     force_z_N: float, mu: float, fraction: float) -> float:
    """The desired yaw moment [N m] clipped to +-``fraction`` x :func:`torsional_friction_limit`
    (``fraction`` inf: unbounded). A larger demand cannot be met by the sole: the corner
    forces it asks exceed the friction cone, the foot twists on the floor and the hip and
    ankle yaw motors saturate (docs/walking.md, the speed walk's side pushes)."""
    if not fraction >= 0.0:  # a negative one flipped the demand's sign, NaN left it unbounded
        raise ConfigError(f"bound_yaw_moment: the fraction of the torsional friction must be a "
                          f"number >= 0 (inf: no bound), got {fraction!r}")
    if not len(points):
        raise InvalidProblemError("bound_yaw_moment: no contact points (a support needs at "
                                  "least one)")
    if math.isinf(fraction):
        return moment_z_Nm
    if force_z_N > 0.0 and mu > 0.0 and fraction >= 0.0:
        # a lower bound of the limit first (compiled): hypot(x, y) >= max(|x|, |y|) and the
        # same sum and products in the same order round monotonically, so a demand within
        # it is within the limit and returned as it is, without the hypots
        rho_low = _sum_of_largest_offsets(points, float(zmp_xy[0]), float(zmp_xy[1]))
        if abs(moment_z_Nm) <= fraction * (mu * float(force_z_N) * rho_low / len(points)):
            return moment_z_Nm
    limit = fraction * torsional_friction_limit(points, zmp_xy, force_z_N, mu)
    return min(max(moment_z_Nm, -limit), limit)


@njit(cache=True)
def _sum_of_largest_offsets(points: np.ndarray, zx: float, zy: float) -> float:
    """sum_i max(|x_i - zx|, |y_i - zy|) in the points' order (NaN if an offset is NaN)."""
    total = 0.0
    for i in range(points.shape[0]):
        dx = abs(points[i, 0] - zx)
        dy = abs(points[i, 1] - zy)
        if dx != dx or dy != dy:
            return math.nan
        total += dx if dx > dy else dy
    return total
