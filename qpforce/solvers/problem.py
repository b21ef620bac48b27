"""The distributor API: a :class:`ContactProblem` in, a :class:`Distribution` out.

Conventions (docs/design.md): forces are the forces ON the robot (ground reaction), world
frame, N; moments are about the CoM, world frame, N m; positions world frame, m.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numba import njit

from ..checks import is_real
from ..errors import InvalidProblemError
from .support import SupportPolygon
from .vectors import real_array, vector3


def zmp_of_wrench(point: np.ndarray, force: np.ndarray, moment: np.ndarray,
                  ground_height_m: float) -> np.ndarray:
    """ZMP (x, y) [m] on the plane z = ``ground_height_m`` of the wrench (F, M about
    ``point``), world frame: from M = (p - c) x F + tau_z e_z with h = c_z - z_g,
    p_x = c_x - (h F_x + M_y) / F_z, p_y = c_y - (h F_y - M_x) / F_z. F_z must be > 0
    (:func:`require_normal_force`). The one place qpforce computes a ZMP (desired,
    requested or measured)."""
    if not is_real(ground_height_m):
        raise InvalidProblemError(f"zmp_of_wrench: the ground height must be a number [m], "
                                  f"got {ground_height_m!r}")
    out = np.empty(2)
    force = vector3(force, "zmp_of_wrench: force")
    require_normal_force(force, "zmp_of_wrench")
    zmp_into(vector3(point, "zmp_of_wrench: the point"), force,
             vector3(moment, "zmp_of_wrench: moment"), float(ground_height_m), out)
    return out


def require_normal_force(force: np.ndarray, what: str) -> None:
    """An ``InvalidProblemError`` naming ``what`` if the force (3,) [N, world] has
    F_z <= 0: such a wrench has no ZMP (F_z = 0 divided by zero, F_z < 0 gave a point the
    ground cannot push through). A NaN passes: its ZMP is NaN, for the caller to handle."""
    fz = float(force[2])
    if fz <= 0.0:
        raise InvalidProblemError(
            f"{what}: a ZMP needs a positive normal force (the ground only pushes), got "
            f"F_z = {fz:.6g} N; bound F_z from below first (e.g. ControllerConfig."
            f"min_normal_force_fraction > 0)")


@njit(cache=True)
def zmp_into(point: np.ndarray, force: np.ndarray, moment: np.ndarray, ground_height_m: float,
             out: np.ndarray) -> None:
    """:func:`zmp_of_wrench` into ``out`` (2,), compiled (F_z = 0: ZeroDivisionError)."""
    h = point[2] - ground_height_m
    out[0] = point[0] - (h * force[0] + moment[1]) / force[2]
    out[1] = point[1] - (h * force[1] - moment[0]) / force[2]


COPLANAR_TOLERANCE_M = 0.02
"""Largest height difference between contact points still treated as one horizontal plane
(a sole tilting on an edge lifts its far corners by a few mm)."""

MIN_LEVER_ARM_M = 0.01
"""The smallest |h| = |c_z - z_g| [m] the truncation moves the ZMP with F_xy: a guard
against the degenerate lever arm, not a friction bound (the distributors and the loop's
guards bound F_xy). Moving the ZMP by d takes |F_xy| = d F_z / |h|: at 1 cm, 10 F_z for a
ZMP 10 cm (a sole's length) outside the support, ten times what a floor's friction
(mu <= 1) gives; closer to the plane it only grows. A standing or walking humanoid's CoM is
0.3-1 m above its soles, 30 times higher or more: only a robot down on its supports comes
this close. The truncation (:func:`qpforce.control.zmp.truncate_to_support`) and pinv's
check of a CoM below its flat contacts take it as the contact plane's thickness."""


@njit(cache=True)
def numpy_sum(values: np.ndarray) -> float:
    """sum of a 1-D float array (any stride) with numpy's order of additions
    (``np.add.reduce``: pairwise over blocks of 128, eight running sums within a block), so
    that the result is numpy's to the last bit without its per-call cost."""
    n = values.shape[0]
    if n > 128:
        half = n // 2
        half -= half % 8
        return numpy_sum(values[:half]) + numpy_sum(values[half:])
    if n < 8:
        total = values[0] if n else 0.0
        for i in range(1, n):
            total += values[i]
        return total
    r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
    r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
    i = 8
    while i + 8 <= n:
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += values[i]
        i += 1
    return total


def mean_height_m(points_in_world: np.ndarray) -> float:
    """Mean z of points (alpha, 3) [m] (numpy's ``points[:, 2].sum() / alpha``)."""
    return contact_plane(points_in_world)[0]


def contact_plane(points_in_world: np.ndarray) -> tuple[float, bool]:
    """(:func:`mean_height_m`, whether the heights differ by at most
    ``COPLANAR_TOLERANCE_M``) of points (alpha, 3): the ground height and flatness test of
    :class:`ContactProblem` from one read of the heights (the spread as Python's
    ``max(z) - min(z)`` of the list: a NaN first stays, a later one is skipped)."""
    if points_in_world.ndim != 2 or points_in_world.shape[1] != 3 \
            or not points_in_world.shape[0]:
        raise InvalidProblemError(f"contact points must be an (alpha >= 1, 3) array (world "
                                  f"frame), got shape {points_in_world.shape}")
    return _contact_plane(points_in_world)


@njit(cache=True)
def _contact_plane(points_in_world: np.ndarray) -> tuple[float, bool]:
    z = points_in_world[:, 2]
    high = low = z[0]
    for i in range(1, z.shape[0]):
        if z[i] > high:
            high = z[i]
        if z[i] < low:
            low = z[i]
    return numpy_sum(z) / z.shape[0], high - low <= COPLANAR_TOLERANCE_M


def contact_frames(normals_in_world: np.ndarray) -> np.ndarray:
    """Rotations (alpha, 3, 3) with columns (t1, t2, n) for unit normals n (alpha, 3):
    t1 is world x projected on the contact plane (world y where n is along x)."""
    n = np.asarray(normals_in_world, dtype=float)
    seed = np.where(np.abs(n[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]),
                    np.array([[0.0, 1.0, 0.0]]))
    t1 = seed - np.einsum("ij,ij->i", seed, n)[:, None] * n
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(n, t1)
    return np.stack([t1, t2, n], axis=2)


def _as_array(name: str, value, expected: str,
              shape: tuple[int, ...] | None = None) -> np.ndarray:
    """``value`` as the problem's own float array, finite and read-only (a copy: the
    caller's array stays as it was, writeable), or an ``InvalidProblemError`` naming the
    field ``name`` and its ``expected`` shape (:func:`~qpforce.solvers.vectors.real_array`);
    ``shape``: the shape it must have, if the caller does not test it itself."""
    arr = real_array(value, name, expected)
    if shape is not None and arr.shape != shape:
        raise InvalidProblemError(f"{name} must have shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InvalidProblemError(f"{name} has NaN or inf entries: {arr}")
    arr.flags.writeable = False  # a value derived from it (moment, zmp) is computed once
    return arr


class lazy_property:  # noqa: N801 - used as a decorator, like functools.cached_property
    """A property computed once per instance and stored in its ``__dict__``: what
    ``functools.cached_property`` does, without the lock Python 3.11 takes on every first
    access (a contact problem is new every control tick)."""

    def __init__(self, func):
        self.func = func
        self.__doc__ = func.__doc__

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, instance, owner=None):
        if instance is None:
            return self
        value = instance.__dict__[self.name] = self.func(instance)
        return value


@dataclass(frozen=True)
class ContactProblem:
    """A request to distribute a desired net contact wrench over contact points.

    Attributes:
        points_in_world: contact points r_Sj, shape (alpha, 3) [m].
        com_in_world: CoM r_C, shape (3,) [m].
        force_in_world: desired total contact force on the robot F = sum_j f_j, (3,) [N]
            (the paper's -f_P; eq. 13: F = m (0, 0, 9.81) + f_u).
        moment_about_com_in_world: desired moment of the contact forces about the CoM, (3,)
            [N m]; None = zero. Its x, y parts shift the ZMP, its z part is the yaw moment
            tau_z of eqs. 16-21.
        desired_zmp_in_world: desired ZMP (x, y) [m] on the contact plane; if given it fixes
            the roll/pitch moment (then ``moment_about_com_in_world`` may only carry z). A
            point (x, y, z) is refused: the ZMP lies on the contact plane, so a z would be
            dropped.
        mu: friction coefficient (>= 0) of the ground.
        min_normal_force_N: lower bound on each point's normal force (>= 0) [N], used by the
            constrained distributors.
        support: the support polygon of the points if the caller has it (a control loop
            caches it per contact set); computed from the points when None.
        joint_torque_map, joint_torque_offset_Nm, joint_torque_limits_Nm: the torque layer's
            affine map tau = offset + map @ f (map (n_joints, 3 alpha), offset (n_joints,))
            and |tau| bounds, for distributors with ``torque_limits=True``.
        normals_in_world: per-point contact normal (alpha, 3), the direction in which the
            surface pushes the robot (normalised on construction); None = world +z for every
            point (flat ground). The friction cone, the pyramid and the normal-force bound of
            each point are taken about its own normal.

    The problem keeps its own copies of the arrays, read-only: an in-place write raises
    numpy's ``ValueError`` (a value derived from them, such as :attr:`moment`, is computed
    once), and the caller's arrays stay as they were. :meth:`unchecked` problems (the
    control loop's) are not made read-only.

    An array field given ragged rows, text, booleans, complex numbers or None is an
    ``InvalidProblemError`` naming the field and its shape, as ``mu`` and
    ``min_normal_force_N`` refuse a string or a bool.
    """

    points_in_world: np.ndarray
    com_in_world: np.ndarray
    force_in_world: np.ndarray
    moment_about_com_in_world: np.ndarray | None = None
    desired_zmp_in_world: np.ndarray | None = None
    mu: float = 1.0
    min_normal_force_N: float = 0.0
    support: SupportPolygon | None = field(default=None, repr=False, compare=False)
    joint_torque_map: np.ndarray | None = field(default=None, repr=False, compare=False)
    joint_torque_offset_Nm: np.ndarray | None = field(default=None, repr=False, compare=False)
    joint_torque_limits_Nm: np.ndarray | None = field(default=None, repr=False, compare=False)
    normals_in_world: np.ndarray | None = None

    zmp_inside_support: ClassVar[bool] = False
    """True when the caller has put ``desired_zmp_in_world`` inside ``support`` (the control
    loop truncates it there, Sec. V-B): distributors then skip their own check. Set only by
    :meth:`unchecked`."""

    def __post_init__(self) -> None:
        pts = _as_array("points_in_world", self.points_in_world, "(alpha, 3)")
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise InvalidProblemError(
                f"points_in_world must have shape (alpha, 3), got {pts.shape}")
        if pts.shape[0] == 0:
            raise InvalidProblemError(
                "points_in_world is empty: at least one contact point is needed to produce "
                "a contact force (a flight phase has no distribution problem)")
        object.__setattr__(self, "points_in_world", pts)
        for name in ("com_in_world", "force_in_world", "moment_about_com_in_world"):
            value = getattr(self, name)
            if value is not None:  # the moment: None for zero
                object.__setattr__(self, name, _as_array(name, value, "(3,)", (3,)))
        if self.desired_zmp_in_world is not None:
            zmp = _as_array("desired_zmp_in_world", self.desired_zmp_in_world, "(2,)")
            if zmp.shape != (2,):  # a point (x, y, z) too: its z would be dropped unseen
                given = f" ({zmp.tolist()})" if zmp.size <= 6 else ""
                raise InvalidProblemError(
                    f"desired_zmp_in_world must have shape (2,), the ZMP's (x, y) on the "
                    f"contact plane [m], got shape {zmp.shape}{given}; give x and y only, "
                    f"e.g. [0.02, 0.0]")
            object.__setattr__(self, "desired_zmp_in_world", zmp)
            m = self.moment_about_com_in_world
            if m is not None and (m[0] != 0.0 or m[1] != 0.0):
                raise InvalidProblemError(
                    "give either desired_zmp_in_world or the roll/pitch moment "
                    "(moment_about_com_in_world[0:2]), not both: the ZMP fixes that moment")
        n = 3 * pts.shape[0]
        torque = (self.joint_torque_map, self.joint_torque_offset_Nm, self.joint_torque_limits_Nm)
        if any(t is not None for t in torque):
            if any(t is None for t in torque):
                raise InvalidProblemError(
                    "give all of joint_torque_map, joint_torque_offset_Nm and "
                    "joint_torque_limits_Nm, or none")
            tmap = _as_array("joint_torque_map", self.joint_torque_map, f"(n_joints, {n})")
            if tmap.ndim != 2 or tmap.shape[1] != n:
                raise InvalidProblemError(
                    f"joint_torque_map must have shape (n_joints, {n}), got {tmap.shape}")
            joints = tmap.shape[0]
            off = _as_array("joint_torque_offset_Nm", self.joint_torque_offset_Nm,
                            f"({joints},)", (joints,))
            try:
                lim = real_array(self.joint_torque_limits_Nm, "joint_torque_limits_Nm",
                                 f"({joints},)")
            except InvalidProblemError:
                lim = np.array(np.nan)  # refused below, quoting what was given
            if lim.shape != (joints,) or np.any(np.isnan(lim)) or np.any(lim <= 0):
                raise InvalidProblemError(
                    f"joint_torque_limits_Nm must be {joints} positive values (inf "
                    f"allowed), got {self.joint_torque_limits_Nm!r}")
            lim.flags.writeable = False
            object.__setattr__(self, "joint_torque_map", tmap)
            object.__setattr__(self, "joint_torque_offset_Nm", off)
            object.__setattr__(self, "joint_torque_limits_Nm", lim)
        if self.normals_in_world is not None:
            normals = _as_array("normals_in_world", self.normals_in_world,
                                f"(alpha, 3) = {pts.shape}", pts.shape)
            norms = np.linalg.norm(normals, axis=1)
            if np.any(norms < 1e-9):
                raise InvalidProblemError(
                    f"normals_in_world has zero rows {np.flatnonzero(norms < 1e-9).tolist()}: "
                    f"each contact needs a unit normal (e.g. (0, 0, 1) for the floor)")
            unit = normals / norms[:, None]
            unit.flags.writeable = False
            object.__setattr__(self, "normals_in_world", unit)
        if self.support is not None and not isinstance(self.support, SupportPolygon):
            raise InvalidProblemError(
                f"support must be the points' SupportPolygon (qpforce.solvers.support."
                f"SupportPolygon.from_points(points)) or None (computed from the points), got "
                f"{self.support!r:.80}")
        for name in ("mu", "min_normal_force_N"):
            value = getattr(self, name)
            if not is_real(value) or not np.isfinite(value):
                raise InvalidProblemError(f"{name} must be a finite number, got {value!r}")
            if value < 0:
                raise InvalidProblemError(f"{name} must be >= 0, got {value}")
            object.__setattr__(self, name, float(value))

    @classmethod
    def unchecked(cls, points_in_world: np.ndarray, com_in_world: np.ndarray,
                  force_in_world: np.ndarray, moment_about_com_in_world: np.ndarray | None,
                  desired_zmp_in_world: np.ndarray | None, mu: float,
                  min_normal_force_N: float, support: SupportPolygon | None = None,
                  torque_terms: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
                  normals_in_world: np.ndarray | None = None,
                  ground_height_m: float | None = None,
                  zmp_inside_support: bool = False,
                  coplanar: bool | None = None) -> ContactProblem:
        """Build without validation, for a control loop whose inputs are finite float arrays
        of the right shapes by construction (the points, CoM and force are copied, not
        checked; the other arrays are kept as given; none is made read-only, which would
        cost the tick a flag per array: the loop and the distributors only read them);
        ``ground_height_m``: the points' mean height if the caller has it (the same sum);
        ``zmp_inside_support``: the desired ZMP is inside ``support`` by construction;
        ``coplanar``: the points' heights are within ``COPLANAR_TOLERANCE_M``, if the caller
        has tested it (:func:`contact_plane`)."""
        problem = object.__new__(cls)
        problem.__dict__.update(
            points_in_world=points_in_world.copy(), com_in_world=com_in_world.copy(),
            force_in_world=force_in_world.copy(),
            moment_about_com_in_world=moment_about_com_in_world,
            desired_zmp_in_world=desired_zmp_in_world, mu=float(mu),
            min_normal_force_N=float(min_normal_force_N), support=support,
            joint_torque_map=None, joint_torque_offset_Nm=None, joint_torque_limits_Nm=None,
            normals_in_world=normals_in_world)
        if ground_height_m is not None:
            problem.__dict__["ground_height_m"] = ground_height_m
        if zmp_inside_support:
            problem.__dict__["zmp_inside_support"] = True
        if normals_in_world is None:  # flat ground: the world's frame at every point
            problem.__dict__["contact_frames"] = None
            if coplanar is not None:  # is_flat_ground, known
                problem.__dict__["is_flat_ground"] = bool(coplanar)
        if torque_terms is not None:
            problem.__dict__.update(joint_torque_map=torque_terms[0],
                                    joint_torque_offset_Nm=torque_terms[1],
                                    joint_torque_limits_Nm=torque_terms[2])
        return problem

    @property
    def n_points(self) -> int:
        return self.points_in_world.shape[0]

    @lazy_property
    def contact_frames(self) -> np.ndarray | None:
        """Per-point rotations (alpha, 3, 3), columns (t1, t2, n), world frame; None when
        every normal is world +z (the local frame is then the world's)."""
        normals = self.normals_in_world
        if normals is None or np.allclose(normals, (0.0, 0.0, 1.0), atol=1e-12):
            return None
        return contact_frames(normals)

    @lazy_property
    def is_flat_ground(self) -> bool:
        """True when the paper's ZMP closed form applies: every normal +z and all points on
        one horizontal plane (within ``COPLANAR_TOLERANCE_M``, 2 cm)."""
        if self.contact_frames is not None:
            return False
        return contact_plane(self.points_in_world)[1]

    @lazy_property
    def ground_height_m(self) -> float:
        """Height of the contact plane (mean z of the points) [m]."""
        return mean_height_m(self.points_in_world)

    @lazy_property
    def support_polygon(self) -> SupportPolygon:
        if self.support is not None:
            return self.support
        return SupportPolygon.from_points(self.points_in_world)

    @lazy_property
    def moment(self) -> np.ndarray:
        """The requested moment about the CoM (3,) [N m], from the ZMP if one was given."""
        given = self.moment_about_com_in_world
        if self.desired_zmp_in_world is None:
            return np.zeros(3) if given is None else given.copy()
        # plain floats: this runs every control tick
        cx, cy, cz = self.com_in_world.tolist()
        fx, fy, fz = self.force_in_world.tolist()
        px, py = self.desired_zmp_in_world.tolist()
        rx, ry, rz = px - cx, py - cy, self.ground_height_m - cz
        yaw = 0.0 if given is None else float(given[2])
        return np.array([ry * fz - rz * fy, rz * fx - rx * fz, yaw])

    @lazy_property
    def zmp(self) -> np.ndarray:
        """The ZMP (x, y) [m] the requested wrench implies on the contact plane.

        From M = (p - c) x F + tau_z e_z with p_z the ground height, h = c_z - p_z:
        p_x = c_x - (h F_x + M_y) / F_z,  p_y = c_y - (h F_y - M_x) / F_z.
        NaN if F_z <= 0 (no ZMP exists).
        """
        if self.desired_zmp_in_world is not None:
            return self.desired_zmp_in_world
        if self.force_in_world[2] <= 0.0:
            return np.full(2, np.nan)
        return zmp_of_wrench(self.com_in_world, self.force_in_world, self.moment,
                             self.ground_height_m)


class DistributionStatus(str, enum.Enum):  # noqa: UP042 - str() shows the member
    """Outcome of one distribution."""

    OPTIMAL = "optimal"
    """Solved; the forces give the requested net force and moment (within tolerance)."""
    RELAXED = "relaxed"
    """Solved within the constraints, but the net wrench differs from the request beyond the
    distributor's ``wrench_tolerance`` (the soft wrench gave way): the forces are valid,
    ``info["force_error_N"]`` and ``info["moment_error_Nm"]`` say by how much."""
    INACCURATE = "inaccurate"
    """The solver stopped at its iteration or time cap; constraints hold within tolerance."""
    FAILED = "failed"
    """No solution; the forces are the closed form clipped to the constraints."""
    FALLBACK = "fallback"
    """The control loop's replacement after a failure (last good forces or clipped closed
    form)."""


def wrench_gave_way(force_error_N: float, moment_error_Nm: float, scale_N: float,
                    tolerance: float, moment_scale_m: float) -> bool:
    """Whether a distribution missed its wrench (:attr:`DistributionStatus.RELAXED`): the
    force error [N] above ``tolerance`` x ``scale_N`` (|F|, at least 1 N), or the moment
    error [N m] above that times ``moment_scale_m`` [m]."""
    tol = tolerance * scale_N
    return force_error_N > tol or moment_error_Nm > tol * moment_scale_m


@dataclass
class Distribution:
    """Contact forces chosen by a distributor.

    Attributes:
        forces_in_world: f_j on the robot, shape (alpha, 3), world frame [N].
        status: :class:`DistributionStatus`.
        solve_time_s: wall time of the distribution [s]; left 0, the control loop times the
            distributor's ``distribute`` call instead (a distributor of one's own).
        info: distributor-specific details (iterations, residuals, ...).
    """

    forces_in_world: np.ndarray
    status: DistributionStatus = DistributionStatus.OPTIMAL
    solve_time_s: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def net_force(self) -> np.ndarray:
        return self.forces_in_world.sum(axis=0)

    def moment_about(self, points_in_world: np.ndarray, point: np.ndarray) -> np.ndarray:
        """Moment of the forces about ``point`` [N m]."""
        return np.cross(points_in_world - point, self.forces_in_world).sum(axis=0)

    def wrench_residual(self, problem: ContactProblem) -> np.ndarray:
        """(force error, moment-about-CoM error), shape (6,), against the request."""
        return np.concatenate([
            self.net_force - problem.force_in_world,
            self.moment_about(problem.points_in_world, problem.com_in_world) - problem.moment,
        ])
