"""Convex contact-force formulations (qp-unilateral, qp-pyramid, socp-cone) in one form.

Variables x = f / s: the forces of all points stacked (f_x1, f_y1, f_z1, f_x2, ...), scaled by
s = max(|F|, 1 N) so that the Hessian is O(1) (docs/design.md, speed). The objective fits the
requested net wrench and stays close to the paper's closed form:

    min_x  1/2 w || W_r (A x - b) ||^2 + 1/2 || x - x_ref ||^2
    s.t.   l <= C x <= u            (normal bounds, friction pyramid, torque limits)
           x_j in SOC(mu)           (socp-cone only)

A (6, 3 alpha) maps forces to (net force, moment about the CoM); W_r scales the moment rows
by 1 / moment_scale_m; b is the requested wrench / s; x_ref is the closed form (eqs. 10-11,
18) on the ZMP projected onto the support polygon. Whenever the closed form is defined and
no inequality is active, A x_ref = b, so x = x_ref exactly: a QP answer is the paper's
distribution minimally corrected by the constraints. ``hard_wrench=True`` turns the fit
into the equality A x = b (can be infeasible).

Friction pyramid with k faces: a_i . f_t <= mu_k f_z with a_i = (cos t_i, sin t_i),
t_i = 2 pi i / k, mu_k = mu cos(pi / k) for the inner pyramid (inscribed in the cone: every
feasible force is inside the true cone) or mu_k = mu for the outer one (circumscribed: it
admits |f_t| up to mu / cos(pi / k), sqrt(2) mu for k = 4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..checks import is_integer, is_real
from ..errors import InvalidOptionError
from .kernels import wrench_fit_into
from .pinv import general_closed_form, wrench_matrix
from .problem import ContactProblem

INF = 1e20

MAX_FRICTION_COEFFICIENT = 1e3
"""The friction coefficient the constraints use at most: a larger one gives the cone's and
the pyramid's rows entries 1e4-1e9 times the normal's, on which OSQP fails and Clarabel
reports inaccurate or relaxed solutions of feasible problems; a tangential force 1000 times
the normal one is never asked of a contact, so the cap changes no solution."""


MIN_MOMENT_SCALE_M = 1e-3
"""The shortest ``moment_scale_m``: the moment rows weigh 1 / l^2 times the force rows, so
the shorter it is, the more problems the backends fail or relax (at 1 mm OSQP failed
problems the default solves; below 1e-154 m 1 / l^2 overflowed and the build raised
``ZeroDivisionError``)."""


MAX_ROW_WEIGHT = 1e8
"""The largest weight a wrench row gets: ``wrench_weight`` w on the force rows, w / l^2 on
the moment rows (l = ``moment_scale_m``; the default 1e4 and 0.1 m: 1e6, so the shortest l
with the default w is 1 cm). Measured against the closed form on a problem no constraint
touches (the QP's answer must be it): at a row weight of 1e8 DAQP, quadprog and qpOASES
give it within 3e-6 of |F| and PIQP within 3e-5, at 1e10 only within 3e-4 / 1e-5 / 1e-4 /
1e-2 (the regularization lost in round-off); OSQP fails from 1e8, ProxQP and Clarabel are
inaccurate from 1e6-1e8; at 1e22 a ProxQP solve takes seconds. For an exact fit use
``hard_wrench=True``."""


MAX_PYRAMID_FACES = 1024
"""The most faces a friction pyramid is given: its rows grow with them (a million faces
asked for gigabytes of constraint matrix), while 128 are already within 0.5 % of the cone."""


@dataclass(frozen=True)
class FormulationOptions:
    """Which constraints, and how the fit is weighted."""

    kind: str = "pyramid"  # "unilateral" | "pyramid" | "cone"
    faces: int = 4
    pyramid: str = "inner"  # "inner" | "outer"
    torque_limits: bool = False
    hard_wrench: bool = False
    wrench_weight: float = 1e4
    moment_scale_m: float = 0.1
    mu: float | None = None  # overrides problem.mu
    min_normal_force_N: float | None = None  # overrides problem.min_normal_force_N

    def __post_init__(self) -> None:
        if self.kind not in ("unilateral", "pyramid", "cone"):
            raise InvalidOptionError(f"kind must be unilateral, pyramid or cone, got {self.kind!r}")
        if not is_integer(self.faces) or not 3 <= self.faces <= MAX_PYRAMID_FACES:
            raise InvalidOptionError(f"faces must be an integer in [3, {MAX_PYRAMID_FACES}] (a "
                                     f"row per face and contact point; 128 faces are within "
                                     f"0.5 % of the exact cone, which socp-cone solves), got "
                                     f"{self.faces!r}")
        object.__setattr__(self, "faces", int(self.faces))  # numpy's integer: Python's
        if self.pyramid not in ("inner", "outer"):
            raise InvalidOptionError(f"pyramid must be 'inner' or 'outer', got {self.pyramid!r}")
        for name in ("wrench_weight", "moment_scale_m"):
            value = getattr(self, name)
            if not is_real(value) or not np.isfinite(value) or value <= 0:
                raise InvalidOptionError(f"{name} must be a number > 0, got {value!r}")
            object.__setattr__(self, name, float(value))
        if self.moment_scale_m < MIN_MOMENT_SCALE_M:
            raise InvalidOptionError(
                f"moment_scale_m must be at least {MIN_MOMENT_SCALE_M:g} m (a length weighing "
                f"moment errors against force errors; 0.1 by default, the CoM height gives "
                f"them equal effect on the ZMP), got {self.moment_scale_m!r}")
        # l * l, not l ** 2: Python's power raises OverflowError beyond l = 1e154 m
        length = self.moment_scale_m
        row_weight = self.wrench_weight * max(1.0, 1.0 / (length * length))
        if not row_weight <= MAX_ROW_WEIGHT:
            raise InvalidOptionError(
                f"wrench_weight {self.wrench_weight:g} with moment_scale_m "
                f"{self.moment_scale_m:g} m weighs a wrench row {row_weight:.3g} times the "
                f"regularization, beyond {MAX_ROW_WEIGHT:g}, where the backends lose the "
                f"closed form the regularization asks for or fail (the default 1e4 and 0.1 m: "
                f"1e6); give a smaller wrench_weight or a longer moment_scale_m, or "
                f"hard_wrench=True for an exact fit")
        for name in ("mu", "min_normal_force_N"):
            value = getattr(self, name)
            if value is not None and (not is_real(value) or not np.isfinite(value)
                                      or value < 0):
                raise InvalidOptionError(f"{name} must be a finite number >= 0 or None (none on "
                                         f"the command line), got {value!r}")
            if value is not None:
                object.__setattr__(self, name, float(value))

    def friction_coefficient(self, problem: ContactProblem) -> float:
        """mu of the constraints: the option's, else the problem's, at most
        :data:`MAX_FRICTION_COEFFICIENT`."""
        mu = problem.mu if self.mu is None else float(self.mu)
        return min(mu, MAX_FRICTION_COEFFICIENT)

    def min_normal_force(self, problem: ContactProblem) -> float:
        return problem.min_normal_force_N if self.min_normal_force_N is None \
            else float(self.min_normal_force_N)


@dataclass
class QPData:
    """One scaled problem: min 1/2 x'Hx + g'x, l <= Cx <= u, [A_eq x = b_eq], [cones]."""

    H: np.ndarray
    g: np.ndarray
    C: np.ndarray
    l: np.ndarray
    u: np.ndarray
    A_eq: np.ndarray | None
    b_eq: np.ndarray | None
    scale_N: float
    x_ref: np.ndarray
    mu: float
    n_points: int
    frames: np.ndarray | None = None  # per-point (t1, t2, n) columns; None = world axes

    @property
    def n(self) -> int:
        return self.H.shape[0]


def reference_forces(problem: ContactProblem) -> np.ndarray:
    """The closed form (:func:`~qpforce.solvers.pinv.general_closed_form`): eqs. 9-11 on the
    ZMP projected onto the support polygon (zero if F_z <= 0) on flat ground, their
    generalisation on other contact sets."""
    return general_closed_form(problem)[0]


class ConstraintCache:
    """The friction/normal rows depend only on (alpha, mu, faces, pyramid, f_min) and the
    contact frames: built once per key (at most ``max_entries`` kept)."""

    def __init__(self, max_entries: int = 64) -> None:
        self._cache: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.max_entries = max_entries

    def rows(self, n_points: int, opts: FormulationOptions, mu: float, fmin_scaled: float,
             frames: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        key = (n_points, opts.kind, opts.faces, opts.pyramid, mu, fmin_scaled,
               None if frames is None else frames.tobytes())
        rows = self._cache.get(key)
        if rows is None:
            if len(self._cache) >= self.max_entries:
                self._cache.clear()
            rows = self._cache[key] = _contact_rows(n_points, opts, mu, fmin_scaled, frames)
        return rows


def _contact_rows(n_points: int, opts: FormulationOptions, mu: float, fmin: float,
                  frames: np.ndarray | None = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows per point in its contact frame, (0, 0, 1) . f_local >= fmin and the pyramid
    faces (cos t, sin t, -mu_k) . f_local <= 0, mapped to world forces by f_local = R^T f."""
    per_point = 1 + (opts.faces if opts.kind == "pyramid" else 0)
    mu_k = mu * (np.cos(np.pi / opts.faces) if opts.pyramid == "inner" else 1.0)
    angles = 2 * np.pi * np.arange(opts.faces) / opts.faces
    block = np.zeros((per_point, 3))
    block[0, 2] = 1.0
    if opts.kind == "pyramid":
        block[1:] = np.stack([np.cos(angles), np.sin(angles), np.full(opts.faces, -mu_k)], 1)
    c = np.zeros((per_point * n_points, 3 * n_points))
    lo = np.full(per_point * n_points, -INF)
    hi = np.zeros(per_point * n_points)
    for j in range(n_points):
        rows = slice(per_point * j, per_point * (j + 1))
        c[rows, 3 * j:3 * j + 3] = block if frames is None else block @ frames[j].T
        lo[per_point * j], hi[per_point * j] = fmin, INF
    return c, lo, hi


class QPBuilder:
    """Builds :class:`QPData` into preallocated arrays (one workspace per contact count) with
    the compiled kernel :func:`~qpforce.solvers.kernels.wrench_fit_into`."""

    def __init__(self, opts: FormulationOptions):
        self.opts = opts
        self.cache = ConstraintCache()
        self._work: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _workspace(self, alpha: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(H, g, x_ref) buffers for alpha points (overwritten by every build)."""
        work = self._work.get(alpha)
        if work is None:
            n = 3 * alpha
            work = self._work[alpha] = (np.empty((n, n)), np.empty(n), np.empty(n))
        return work

    def build(self, problem: ContactProblem, x_ref_forces: np.ndarray | None = None) -> QPData:
        """The scaled QP of ``problem``; ``x_ref_forces`` (alpha, 3) [N] defaults to
        :func:`reference_forces`. H, g and x_ref are the builder's buffers (copy them to keep
        them past the next build)."""
        opts = self.opts
        alpha = problem.n_points
        fx, fy, fz = problem.force_in_world.tolist()
        norm = math.sqrt(fx * fx + fy * fy + fz * fz)
        scale = norm if norm > 1.0 else 1.0
        mu = opts.friction_coefficient(problem)
        fmin = opts.min_normal_force(problem) / scale
        if x_ref_forces is None:
            x_ref_forces = reference_forces(problem)
        frames = problem.contact_frames
        c, lo, hi = self.cache.rows(alpha, opts, mu, fmin, frames)
        if opts.torque_limits:
            c, lo, hi = _with_torque_rows(problem, c, lo, hi, scale)
        if opts.hard_wrench:
            x_ref = x_ref_forces.reshape(-1) / scale
            a = wrench_matrix(problem.points_in_world, problem.com_in_world)
            a[3:] /= opts.moment_scale_m
            b = np.concatenate([problem.force_in_world, problem.moment / opts.moment_scale_m])
            return QPData(np.eye(3 * alpha), -x_ref, c, lo, hi, a, b / scale, scale, x_ref, mu,
                          alpha, frames)
        h, g, x_ref = self._workspace(alpha)
        # the problem's own arrays are C-ordered floats by construction (one compiled
        # specialisation); the reference forces may be anyone's
        wrench_fit_into(problem.points_in_world, problem.com_in_world, problem.force_in_world,
                        problem.moment, np.ascontiguousarray(x_ref_forces, dtype=float),
                        opts.wrench_weight, opts.moment_scale_m, scale, h, g, x_ref)
        return QPData(h, g, c, lo, hi, None, None, scale, x_ref, mu, alpha, frames)


def build(problem: ContactProblem, opts: FormulationOptions,
          cache: ConstraintCache | None = None) -> QPData:
    """The scaled QP (or SOCP data) of ``problem`` (a fresh copy of every array)."""
    qp = QPBuilder(opts)
    if cache is not None:
        qp.cache = cache
    data = qp.build(problem)
    data.H, data.g, data.x_ref = data.H.copy(), data.g.copy(), data.x_ref.copy()
    return data


def _with_torque_rows(problem: ContactProblem, c, lo, hi, scale):
    m = problem.joint_torque_map
    off = problem.joint_torque_offset_Nm
    lim = problem.joint_torque_limits_Nm
    if m is None or off is None or lim is None:
        raise InvalidOptionError(
            "torque_limits=True needs the problem's joint_torque_map, joint_torque_offset_Nm "
            "and joint_torque_limits_Nm (the controller fills them)")
    finite = np.isfinite(lim)
    rows = (m[finite] * scale) / lim[finite, None]
    lo_t = (-lim[finite] - off[finite]) / lim[finite]
    hi_t = (lim[finite] - off[finite]) / lim[finite]
    return np.vstack([c, rows]), np.concatenate([lo, lo_t]), np.concatenate([hi, hi_t])


def to_local(forces: np.ndarray, frames: np.ndarray | None) -> np.ndarray:
    """World forces (alpha, 3) in their contact frames (t1, t2, n components)."""
    return np.array(forces, dtype=float) if frames is None \
        else np.einsum("jik,ji->jk", frames, forces)


def to_world(local: np.ndarray, frames: np.ndarray | None) -> np.ndarray:
    """Inverse of :func:`to_local`."""
    return local if frames is None else np.einsum("jik,jk->ji", frames, local)


def clip_to_constraints(forces: np.ndarray, mu: float, fmin: float,
                        frames: np.ndarray | None = None) -> np.ndarray:
    """Each force moved into {f_n >= fmin, |f_t| <= mu f_n} (normal raised, tangent shrunk),
    in each point's contact frame (``frames`` (alpha, 3, 3), None = world z normals)."""
    if frames is not None:
        return to_world(clip_to_constraints(to_local(forces, frames), mu, fmin), frames)
    out = np.array(forces, dtype=float, copy=True)
    out[:, 2] = np.maximum(out[:, 2], fmin)
    tangential = np.linalg.norm(out[:, :2], axis=1)
    limit = mu * out[:, 2]
    over = tangential > limit
    if np.any(over):
        out[over, :2] *= (limit[over] / tangential[over])[:, None]
    return out
