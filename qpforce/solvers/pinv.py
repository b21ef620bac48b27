"""The paper's closed-form distributor (Sec. III-B, III-E): eqs. 9-11 and 16-18.

Normal forces (eq. 10): f_z = A_z^# f_zP [x_P, y_P, 1]^T with the RIGHT pseudo-inverse
A_z^# = A_z^T (A_z A_z^T)^-1 (the paper prints A_z^T (A_z^T A_z)^-1, a misprint: A_z^T A_z is
alpha x alpha of rank 3, singular for alpha > 3). The horizontal GAF is distributed with the
same weights (eq. 11: A is A_z repeated per axis), so every f_j = w_j F is parallel to F and
the wrench's line of action passes through the ZMP.

Yaw moment (eqs. 16-18, 21): the remaining moment tau_z is added as horizontal forces, the
minimum-norm solution of {B f_xy = tau_z, sum_j f_xy,j = 0}: B^# with positions taken from
the contact points' centroid. That is the paper's B^# (eq. 18, with eq. 17's row fixed to
[-y_1, x_1, ..., -y_a, x_a] over (f_x1, f_y1, ..., f_xa, f_ya)) made not to disturb the net
force, which B^# alone does whenever the contacts' centroid is not below the CoM.

Computation: with the centroid p0 and offsets d_j = p_j - p0 (x, y), the right pseudo-inverse
of A_z reduces to w_j = 1/alpha + d_j^T S^+ (p_zmp - p0), S = sum_j d_j d_j^T (2 x 2): no
alpha x alpha matrix, no np.linalg.pinv. Collinear points (rank-deficient A_z) give the
minimum-norm least-squares weights through S^+; they are exact when the ZMP lies on the line.
"""

from __future__ import annotations

import time

import numpy as np

from ..checks import is_real
from ..errors import InvalidOptionError, InvalidProblemError, ZMPOutsideSupportError
from .interface import DistributorBase, flag_option, require_problem
from .kernels import closed_form_into, wrench_errors
from .problem import (
    COPLANAR_TOLERANCE_M,
    MIN_LEVER_ARM_M,
    ContactProblem,
    Distribution,
    DistributionStatus,
    wrench_gave_way,
)
from .support import SupportPolygon, clip_polygon


def distribution_matrix(points_in_world: np.ndarray) -> np.ndarray:
    """A_z of eq. 9, shape (3, alpha): rows x_Sj, y_Sj, 1."""
    pts = np.asarray(points_in_world, dtype=float)
    return np.vstack([pts[:, 0], pts[:, 1], np.ones(len(pts))])


def moment_distribution_matrix(points_in_world: np.ndarray, com_in_world: np.ndarray) -> np.ndarray:
    """B of eq. 17, shape (1, 2 alpha): [-y_S1, x_S1, ..., -y_Sa, x_Sa] (positions from the CoM)
    over the force ordering (f_x1, f_y1, ..., f_xa, f_ya) (the paper misprints x_S2 in the
    first pair and swaps the last pair's order)."""
    r = np.asarray(points_in_world, dtype=float)[:, :2] - np.asarray(com_in_world)[:2]
    return np.stack([-r[:, 1], r[:, 0]], axis=1).reshape(1, -1)


def right_pseudo_inverse(a: np.ndarray) -> np.ndarray:
    """A^T (A A^T)^-1 for a wide full-row-rank A (eq. 10 as intended)."""
    return a.T @ np.linalg.inv(a @ a.T)


class ClosedFormDistributor(DistributorBase):
    """``pinv``: the paper's minimum-norm closed form. On flat ground (the ZMP formulation)
    the CoM must not be under the contacts' plane, c_z > z_g - ``MIN_LEVER_ARM_M`` [m] (1 cm):
    an ``InvalidProblemError`` otherwise (in the control loop a counted failure, replaced by
    the fallback's forces).
    Options:

    - ``zmp_tolerance_m`` (default 1e-6): how far outside the support polygon the requested ZMP
      may be before :class:`ZMPOutsideSupportError` is raised. The controller truncates the ZMP
      to the polygon before asking (Sec. V-B), so in the loop this never triggers.
    - ``general_contacts`` (default True): contact sets that are not one horizontal plane
      (heights differing by more than 2 cm, ``problem.COPLANAR_TOLERANCE_M``, or a normal
      other than +z) get :func:`general_closed_form`: parallel forces through the wrench's
      line of action (eqs. 9-11 generalised to points at any height: hands on a table) or,
      with tilted normals (a wall), eq. 10's minimum norm applied to the whole wrench.
      False raises :class:`InvalidProblemError` for them instead. Neither bounds the
      normal forces: pulling or sliding is the QP distributors' job.
    - ``nonnegative_region`` (default False): offer the controller
      :meth:`admissible_zmp_region`, so that the desired ZMP is truncated to where every
      corner force is >= 0 instead of to the whole support polygon. Physically consistent,
      but it halves the lateral ZMP range in double support (measured: the largest lateral
      push survived in the squat drops from 200 N to 100 N with the stiff gains); the
      constrained QP distributors keep the whole range without pulling.
    """

    name = "pinv"

    def __init__(self, zmp_tolerance_m: float = 1e-6, general_contacts: bool = True,
                 nonnegative_region: bool = False):
        if not is_real(zmp_tolerance_m) or not np.isfinite(zmp_tolerance_m) \
                or zmp_tolerance_m < 0:
            raise InvalidOptionError(f"zmp_tolerance_m must be a number >= 0, got "
                                     f"{zmp_tolerance_m!r}")
        self.zmp_tolerance_m = float(zmp_tolerance_m)
        self.general_contacts = flag_option(general_contacts, "general_contacts")
        self.nonnegative_region = flag_option(nonnegative_region, "nonnegative_region")
        self.options = {"zmp_tolerance_m": self.zmp_tolerance_m,
                        "general_contacts": self.general_contacts,
                        "nonnegative_region": self.nonnegative_region}

    def admissible_zmp_region(self, points_in_world: np.ndarray,
                              support: SupportPolygon) -> SupportPolygon:
        """``nonnegative_zmp_region`` if the option is on, else ``support`` unchanged."""
        if not self.nonnegative_region:
            return support
        return self.nonnegative_zmp_region(points_in_world, support)

    def nonnegative_zmp_region(self, points_in_world: np.ndarray,
                               support: SupportPolygon) -> SupportPolygon:
        """The part of ``support`` where the closed form's normal forces are all >= 0.

        w_j(p) = 1/alpha + d_j^T S^-1 (p - p0) is affine in the ZMP p, so {w_j >= 0} is a
        half-plane per point; in double support it is about the inner half of each sole
        (|y| <= 5.3 cm for Model I's feet). Outside it the minimum-norm corners pull, which a
        foot cannot do (it tilts). Collinear or single points: the support itself.
        """
        pts = points_in_world[:, :2]
        alpha = len(pts)
        centroid = pts.mean(axis=0)
        d = pts - centroid
        s = d.T @ d
        if alpha < 3 or np.linalg.det(s) <= 1e-10 * np.trace(s) ** 2 or len(support.vertices) < 3:
            return support
        a = d @ np.linalg.inv(s)  # rows: w_j = 1/alpha + a_j . (p - p0) >= 0
        vertices = support.vertices
        for a_j in a:
            vertices = clip_polygon(vertices, a_j, float(a_j @ centroid) - 1.0 / alpha)
            if len(vertices) < 3:
                return SupportPolygon.unchecked(np.array([centroid]))
        return SupportPolygon.unchecked(vertices)

    def distribute(self, problem: ContactProblem) -> Distribution:
        start = time.perf_counter()
        require_problem(problem, self.name)
        if not problem.is_flat_ground:
            if not self.general_contacts:
                z = problem.points_in_world[:, 2]
                raise InvalidProblemError(
                    f"pinv (the ZMP closed form) needs contact points on one horizontal "
                    f"plane with +z normals; heights differ by {np.ptp(z):.4f} m "
                    f"(tolerance {COPLANAR_TOLERANCE_M} m) or a normal is tilted. Allow "
                    f"general_contacts=True or use a QP distributor")
            forces, kind = general_closed_form(problem)
            return _general_distribution(problem, forces, kind, start)
        self._check_com_above_plane(problem)
        force = problem.force_in_world
        if force[2] <= 0.0:
            raise InvalidProblemError(
                f"pinv needs a positive normal force (the ground only pushes), got "
                f"F_z = {force[2]:.6g} N; bound F_z from below (Sec. V-B) before distributing")
        zmp = problem.zmp
        if not problem.zmp_inside_support:
            self._check_zmp(problem, zmp)
        m = problem.moment_about_com_in_world
        yaw = 0.0 if m is None else float(m[2])  # the ZMP fixes only the roll/pitch moment
        forces, code = _problem_closed_form(problem, zmp, yaw)
        if code & NONFINITE:  # inputs beyond floating point's products: nothing to apply
            return Distribution(np.zeros_like(forces), DistributionStatus.FAILED,
                                time.perf_counter() - start, {"nonfinite_solution": True})
        info = {"yaw_moment_unachievable": True} if code & YAW_UNACHIEVABLE else {}
        return Distribution(forces, DistributionStatus.OPTIMAL,
                            time.perf_counter() - start, info)

    def _check_com_above_plane(self, problem: ContactProblem) -> None:
        """:class:`InvalidProblemError` for a CoM below the flat contacts' plane by
        ``MIN_LEVER_ARM_M`` (1 cm) or more: the ZMP formulation (eqs. 9-11) is of a robot
        standing on its contacts, with the lever arm h = c_z - z_g [m] (z_g the points' mean
        height, the ZMP's plane) > 0; within 1 cm of the plane is the plane's case (a robot
        down on its supports, whose ZMP the loop projects with F kept). A CoM under flat
        contacts pushing up is a CoM and points in different frames, or a robot hanging from
        them (hands on a bar), for the QP distributors."""
        com_z, plane_z = float(problem.com_in_world[2]), problem.ground_height_m
        lever_arm = com_z - plane_z
        if lever_arm > -MIN_LEVER_ARM_M:
            return
        z = problem.points_in_world[:, 2]
        raise InvalidProblemError(
            f"pinv (the ZMP closed form) needs the CoM above the contacts' plane: the CoM is "
            f"at z = {com_z:.4g} m, the contacts at z = {z.min():.4g} to {z.max():.4g} m "
            f"(their plane at {plane_z:.4g} m), so the ZMP's lever arm c_z - z_g = "
            f"{lever_arm:.4g} m puts the CoM under them (more than MIN_LEVER_ARM_M = "
            f"{MIN_LEVER_ARM_M:g} m below the plane; a standing robot's CoM is 0.3-1 m above "
            f"its soles); give the CoM and the points in one world frame, or for contacts "
            f"above the CoM (hands on a bar) a QP distributor, e.g. qp-pyramid")

    def _check_zmp(self, problem: ContactProblem, zmp: np.ndarray) -> None:
        """:class:`ZMPOutsideSupportError` if the requested ZMP is farther than
        ``zmp_tolerance_m`` outside the problem's support polygon."""
        polygon = problem.support_polygon
        distance = polygon.signed_distance(zmp)
        if distance > self.zmp_tolerance_m:
            raise ZMPOutsideSupportError(
                f"requested ZMP ({zmp[0]:.4f}, {zmp[1]:.4f}) m lies {distance * 1e3:.2f} mm "
                f"outside the support polygon; truncate it first "
                f"(qpforce.control.zmp.truncate_to_support) or use a constrained QP distributor",
                zmp=zmp, vertices=polygon.vertices, distance_m=distance)


def wrench_matrix(points_in_world: np.ndarray, com_in_world: np.ndarray) -> np.ndarray:
    """G (6, 3 alpha): stacked forces (f_x1, f_y1, f_z1, ...) -> (net force, moment about
    the CoM), the moment rows being sum_j (p_j - c) x f_j."""
    r = np.asarray(points_in_world, dtype=float) - np.asarray(com_in_world, dtype=float)
    alpha = len(r)
    g = np.zeros((6, 3 * alpha))
    for axis in range(3):
        g[axis, axis::3] = 1.0
    g[3, 1::3], g[3, 2::3] = -r[:, 2], r[:, 1]
    g[4, 0::3], g[4, 2::3] = r[:, 2], -r[:, 0]
    g[5, 0::3], g[5, 1::3] = -r[:, 1], r[:, 0]
    return g


def minimum_norm_forces(points_in_world: np.ndarray, com_in_world: np.ndarray,
                        force_in_world: np.ndarray, moment_about_com: np.ndarray) -> np.ndarray:
    """min sum |f_j|^2 s.t. G f = (F, M): eq. 10's criterion applied to the whole wrench, the
    closed form for contacts not on one horizontal plane (hands on a table, a wall).
    Minimum-norm least squares (exact when G has full row rank), forces (alpha, 3) [N]."""
    g = wrench_matrix(points_in_world, com_in_world)
    w = np.concatenate([force_in_world, moment_about_com])
    return np.linalg.lstsq(g, w, rcond=None)[0].reshape(-1, 3)


def parallel_forces(points_in_world: np.ndarray, com_in_world: np.ndarray,
                    force_in_world: np.ndarray, moment_about_com: np.ndarray) -> np.ndarray:
    """Eqs. 9-11 for points at any height: f_j = w_j F with the minimum-norm weights such
    that sum w_j = 1 and the roll and pitch moments of sum_j w_j (p_j - c) x F are M's (as
    the ZMP fixes them in eq. 9; for coplanar points these are eq. 10's weights exactly).
    The yaw moment left is added as eq. 18 does, by :func:`minimum_norm_forces` with zero
    net force and zero roll/pitch moment (for coplanar points: the paper's B^# forces).
    Every point then uses the same friction ratio |F_t| / F_n."""
    r = np.asarray(points_in_world, dtype=float) - np.asarray(com_in_world, dtype=float)
    force = np.asarray(force_in_world, dtype=float)
    a = np.vstack([np.ones(len(r)), np.cross(r, force)[:, :2].T])  # (3, alpha)
    w = np.linalg.lstsq(a, np.array([1.0, moment_about_com[0], moment_about_com[1]]),
                        rcond=None)[0]
    forces = np.multiply.outer(w, force)
    residual = moment_about_com - np.cross(r, forces).sum(axis=0)
    if np.abs(residual).max() > 1e-12 * (1.0 + np.abs(moment_about_com).max()):
        forces += minimum_norm_forces(points_in_world, com_in_world, np.zeros(3), residual)
    return forces


def general_closed_form(problem: ContactProblem) -> tuple[np.ndarray, str]:
    """The closed form for any contact set: (forces (alpha, 3) [N], which one was used).

    ``"zmp"``: the paper's eqs. 9-11, 18 on flat ground (on the ZMP projected onto the
    support polygon); ``"parallel"``: :func:`parallel_forces` for +z normals at different
    heights (equal to eqs. 9-11 for coplanar points, so the switch at the 2 cm coplanar
    tolerance is continuous up to the tilt's height effect); ``"minimum-norm"``:
    :func:`minimum_norm_forces` when a normal is tilted."""
    force = problem.force_in_world
    if problem.is_flat_ground:
        if force[2] <= 0.0:
            return np.zeros((problem.n_points, 3)), "zmp"
        zmp = problem.support_polygon.project(problem.zmp)
        m = problem.moment_about_com_in_world
        yaw = 0.0 if m is None else float(m[2])
        return _problem_closed_form(problem, zmp, yaw)[0], "zmp"
    if problem.contact_frames is None:
        return parallel_forces(problem.points_in_world, problem.com_in_world, force,
                               problem.moment), "parallel"
    return minimum_norm_forces(problem.points_in_world, problem.com_in_world, force,
                               problem.moment), "minimum-norm"


GENERAL_WRENCH_TOLERANCE = 1e-3
"""The general closed form's share of |F| (at least 1 N) its force may miss, and of |F| x
``GENERAL_MOMENT_SCALE_M`` its moment, before its answer is RELAXED (the QPs' defaults)."""
GENERAL_MOMENT_SCALE_M = 0.1
"""[m], as the QPs' default ``moment_scale_m``."""


def _general_distribution(problem: ContactProblem, forces: np.ndarray, kind: str,
                          start_s: float) -> Distribution:
    """The general closed form's answer: OPTIMAL if it meets the requested wrench within
    ``GENERAL_WRENCH_TOLERANCE``, else RELAXED (points at different heights or tilted
    normals that cannot give it: the least-squares forces), with ``force_error_N`` and
    ``moment_error_Nm`` in ``info`` either way."""
    force_error, moment_error = wrench_errors(
        problem.points_in_world, problem.com_in_world, forces, problem.force_in_world,
        problem.moment)
    norm = float(np.linalg.norm(problem.force_in_world))
    missed = wrench_gave_way(force_error, moment_error, max(norm, 1.0),
                             GENERAL_WRENCH_TOLERANCE, GENERAL_MOMENT_SCALE_M)
    return Distribution(forces, DistributionStatus.RELAXED if missed
                        else DistributionStatus.OPTIMAL, time.perf_counter() - start_s,
                        {"general_contacts": kind, "force_error_N": force_error,
                         "moment_error_Nm": moment_error})


YAW_UNACHIEVABLE, NONFINITE = 1, 2
"""The status bits of :func:`~qpforce.solvers.kernels.closed_form_into`."""


def _problem_closed_form(problem: ContactProblem, zmp_xy: np.ndarray, yaw_moment_Nm: float
                         ) -> tuple[np.ndarray, int]:
    """:func:`closed_form_forces` of a problem's own arrays (float arrays by construction:
    the kernel is called on them as they are), with the kernel's status bits."""
    return _closed_form(problem.points_in_world, problem.com_in_world, problem.force_in_world,
                        zmp_xy, yaw_moment_Nm)


def _closed_form(points: np.ndarray, com: np.ndarray, force: np.ndarray, zmp_xy: np.ndarray,
                 yaw_moment_Nm: float) -> tuple[np.ndarray, int]:
    forces = np.empty((points.shape[0], 3))
    code = closed_form_into(points, com, force, float(zmp_xy[0]), float(zmp_xy[1]),
                            float(yaw_moment_Nm), forces)
    return forces, int(code)


def closed_form_forces(
    points_in_world: np.ndarray, com_in_world: np.ndarray, force_in_world: np.ndarray,
    zmp_xy: np.ndarray, yaw_moment_Nm: float,
) -> tuple[np.ndarray, bool]:
    """Eqs. 10, 11, 18, 21: forces (alpha, 3) [N] and whether the yaw moment was achievable.

    The compiled kernel :func:`~qpforce.solvers.kernels.closed_form_into` (scalar
    arithmetic on the 2 x 2 system S = sum d d^T, see the module docstring; the rank-one,
    collinear case uses S^+ = S / tr(S)^2).
    """
    c = np.ascontiguousarray
    forces, code = _closed_form(c(points_in_world, dtype=float), c(com_in_world, dtype=float),
                                c(force_in_world, dtype=float), zmp_xy, yaw_moment_Nm)
    return forces, not code & YAW_UNACHIEVABLE
