"""QP/SOCP distributors: qp-unilateral, qp-pyramid, socp-cone (see ``formulation``)."""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from ..checks import is_integer, is_real
from ..errors import InvalidOptionError
from .backends import SolverSettings, make_backend
from .formulation import (
    FormulationOptions,
    QPBuilder,
    QPData,
    clip_to_constraints,
    reference_forces,
    to_local,
    to_world,
)
from .interface import ZMP_TRUNCATIONS, DistributorBase, flag_option, require_problem
from .kernels import all_finite, max_violation, wrench_errors
from .problem import ContactProblem, Distribution, DistributionStatus, wrench_gave_way

DEFAULT_QP_SOLVER = "proxqp"
# violations (fraction of |F|) up to this are floating-point rounding of active constraints
# (1e-17 typical: 1e-14 N at 1 kN) and are not cleaned up; far inside the acceptance tests'
# 1e-7 N and 1e-6 |f|
ROUNDING_VIOLATION = 1e-12
MAX_ITERATIONS = 2**31 - 1
"""The largest ``max_iter``: the backends take it as a C int (OSQP failed every solve on
2**31, Clarabel's setup raised ``OverflowError`` beyond 2**63)."""


def enforce_constraints(forces: np.ndarray, opts: FormulationOptions, mu: float,
                        fmin: float, frames: np.ndarray | None = None) -> np.ndarray:
    """Remove the solver-tolerance violations (normal bound, cone or pyramid faces) by
    raising f_n and shrinking f_t in each contact frame; a no-op on feasible forces."""
    if frames is not None:
        local = enforce_constraints(to_local(forces, frames), opts, mu, fmin)
        return to_world(local, frames)
    out = forces.copy()
    np.maximum(out[:, 2], fmin, out=out[:, 2])
    if opts.kind == "cone":
        return clip_to_constraints(out, mu, fmin)
    if opts.kind == "pyramid":
        mu_k = mu * (np.cos(np.pi / opts.faces) if opts.pyramid == "inner" else 1.0)
        t = 2 * np.pi * np.arange(opts.faces) / opts.faces
        worst = (out[:, 0:1] * np.cos(t) + out[:, 1:2] * np.sin(t)).max(axis=1)
        limit = mu_k * out[:, 2]
        over = worst > limit
        if np.any(over):
            out[over, :2] *= (np.maximum(limit[over], 0.0) / worst[over])[:, None]
    return out


def _checked_truncation(value, kind: str, options: FormulationOptions) -> str:
    """``zmp_truncation`` checked: one of :data:`ZMP_TRUNCATIONS`; "fit" refused with
    ``hard_wrench`` (the GAF's wrench exactly: infeasible whenever its ZMP leaves the
    support) and warned of for qp-unilateral (nothing bounds the horizontal force it fits:
    of the driven walk's 96-push grid it survived 8 at l = 0.67 m, qp-pyramid 80;
    docs/walking.md)."""
    if not isinstance(value, str) or value not in ZMP_TRUNCATIONS:
        raise InvalidOptionError(f"zmp_truncation must be one of {', '.join(ZMP_TRUNCATIONS)} "
                                 f"(paper: the truncated wrench of footnote 2; fit: the "
                                 f"wrench as the GAF asks it, fitted), got {value!r}")
    if value == "fit" and options.hard_wrench:
        raise InvalidOptionError("zmp_truncation='fit' with hard_wrench=True asks the GAF's "
                                 "wrench exactly, which no forces in the support give once its "
                                 "ZMP leaves the support: give one of them")
    if value == "fit" and kind == "unilateral":
        warnings.warn("zmp_truncation='fit' with qp-unilateral: its normal bounds alone do "
                      "not bound the horizontal force the fit takes from the GAF, and the feet "
                      "slip (pushed walks fall); qp-pyramid or socp-cone bound it by friction",
                      stacklevel=4)
    return value


class QPDistributor(DistributorBase):
    """A convex distributor: a formulation solved by a backend, checked by residuals.

    Options (validated): ``solver`` (backend name), ``mu`` (overrides the problem's),
    ``faces``, ``pyramid`` ("inner"/"outer"), ``torque_limits``, ``hard_wrench``,
    ``wrench_weight``, ``moment_scale_m`` (the length l that weighs a moment error M against a
    force error: |F - F_d|^2 + |M - M_d|^2 / l^2; larger l gives the force priority; at
    least 1 mm, ``MIN_MOMENT_SCALE_M``, and ``wrench_weight`` / l^2 at most
    ``MAX_ROW_WEIGHT``, 1e8: 1 cm with the default weight),
    ``min_normal_force_N``, ``max_iter``, ``time_limit_s`` (for the solvers that take a time
    limit: osqp, clarabel and qpsolvers' osqp and clarabel; DAQP, ProxQP and casadi's are
    bounded by ``max_iter`` alone), ``eps_abs`` (the backends' absolute tolerance on the
    forces over |F|),
    ``zmp_truncation`` ("paper" or "fit", :data:`~qpforce.solvers.interface.ZMP_TRUNCATIONS`:
    in a control loop, be given the wrench the ZMP's truncation leaves, or the GAF's wrench
    itself, which the fit then trades against the constraints by ``moment_scale_m``; "fit"
    needs the friction constraints, qp-pyramid or socp-cone, and excludes ``hard_wrench``),
    ``accept_tolerance`` (largest constraint violation, relative to |F|, still accepted and
    cleaned up; beyond it the solve is FAILED), ``warm_start``, ``wrench_tolerance`` (a
    solution whose net force misses the request by more than this fraction of |F|, or its
    moment by more than this fraction of |F| times ``moment_scale_m``, is RELAXED, not
    OPTIMAL; the errors are in ``info``). The three tolerances are fractions of |F|, in
    (0, 1).
    """

    def __init__(self, kind: str, solver: str | None = None, mu: float | None = None,
                 faces: int = 4, pyramid: str = "inner", torque_limits: bool = False,
                 hard_wrench: bool = False, wrench_weight: float = 1e4,
                 moment_scale_m: float = 0.1, min_normal_force_N: float | None = None,
                 max_iter: int = 500,
                 time_limit_s: float = 0.005, eps_abs: float = 1e-9,
                 accept_tolerance: float = 1e-4, warm_start: bool = True,
                 wrench_tolerance: float = 1e-3, zmp_truncation: str = "paper"):
        cones = kind == "cone"
        if solver is None:  # only None: an empty name is refused, not read as the default
            solver = "clarabel" if cones else DEFAULT_QP_SOLVER
        if not isinstance(solver, str):
            raise InvalidOptionError(f"solver must be a name, got {solver!r}")
        if not is_integer(max_iter) or not 1 <= max_iter <= MAX_ITERATIONS:
            raise InvalidOptionError(f"max_iter must be an integer in [1, {MAX_ITERATIONS}] "
                                     f"(the solvers' C int), got {max_iter!r}")
        if not is_real(time_limit_s) or not np.isfinite(time_limit_s) or time_limit_s <= 0:
            raise InvalidOptionError(f"time_limit_s must be a number > 0, got {time_limit_s!r}")
        for key, value in (("eps_abs", eps_abs), ("accept_tolerance", accept_tolerance),
                           ("wrench_tolerance", wrench_tolerance)):
            # fractions of |F| (the QP is solved for f / |F|): at 1 an error as large as the
            # request passes (wrench_tolerance=1e10 called a 6 % miss of F OPTIMAL)
            if not is_real(value) or not np.isfinite(value) or not 0 < value < 1:
                raise InvalidOptionError(
                    f"{key} must be a number in (0, 1), a fraction of the requested force "
                    f"|F| (the QP is solved for the forces over |F|; at 1 an error as large "
                    f"as the request would pass), got {value!r}")
        self.options = FormulationOptions(kind, faces, pyramid,
                                          flag_option(torque_limits, "torque_limits"),
                                          flag_option(hard_wrench, "hard_wrench"),
                                          wrench_weight, moment_scale_m, mu, min_normal_force_N)
        self.zmp_truncation = _checked_truncation(zmp_truncation, kind, self.options)
        self.settings = SolverSettings(int(max_iter), float(time_limit_s), float(eps_abs),
                                       flag_option(warm_start, "warm_start"))
        self.backend = make_backend(solver, self.settings, cones=cones)
        self.accept_tolerance = float(accept_tolerance)
        self.wrench_tolerance = float(wrench_tolerance)
        base = {"unilateral": "qp-unilateral", "pyramid": "qp-pyramid", "cone": "socp-cone"}[kind]
        self.name = f"{base}/{solver}"
        self._builder = QPBuilder(self.options)
        self.needs_torque_map = self.options.torque_limits

    def formulate(self, problem: ContactProblem) -> QPData:
        """The scaled QP this distributor solves for ``problem`` (the builder's buffers:
        copy H and g to keep them past the next call)."""
        return self._builder.build(problem)

    def distribute(self, problem: ContactProblem) -> Distribution:
        start = time.perf_counter()
        require_problem(problem, self.name)
        opts = self.options
        reference = reference_forces(problem)
        qp = self._builder.build(problem, reference)
        if not math.isfinite(qp.scale_N):  # |F| beyond floating point: nothing to solve
            return self._failed(problem, reference, start, {"nonfinite_scale": True})
        try:
            result = self.backend.solve(qp)
        except Exception as exc:  # noqa: BLE001 - a backend crash is a failed solve
            return self._failed(problem, reference, start, {"error": repr(exc)})
        info = {"iterations": result.iterations, **result.info}
        if result.x is None or result.status == "failed":
            return self._failed(problem, reference, start, info)
        x = result.x
        violation = self._violation(qp, x)
        info["max_violation"] = violation
        if not violation <= self.accept_tolerance:  # also catches NaN
            return self._failed(problem, reference, start, info)
        forces = x.reshape(-1, 3) * qp.scale_N
        if not all_finite(forces):  # an overflow of the scaling (x itself is finite)
            info["nonfinite_solution"] = True
            return self._failed(problem, reference, start, info)
        if violation > ROUNDING_VIOLATION:  # below it: rounding (1e-17 typical), leave it
            forces = enforce_constraints(forces, opts, qp.mu, opts.min_normal_force(problem),
                                         qp.frames)
        status = DistributionStatus.OPTIMAL if result.status == "optimal" \
            else DistributionStatus.INACCURATE
        force_error, moment_error = wrench_errors(
            problem.points_in_world, problem.com_in_world, forces, problem.force_in_world,
            problem.moment)
        info["force_error_N"], info["moment_error_Nm"] = force_error, moment_error
        # RELAXED: a solution the constraints kept from the wrench; an iterate stopped at its
        # cap that misses the wrench is INACCURATE, the errors in ``info``
        if status is DistributionStatus.OPTIMAL and \
                self._relaxed(force_error, moment_error, qp.scale_N):
            status = DistributionStatus.RELAXED
        return Distribution(forces, status, time.perf_counter() - start, info)

    def _relaxed(self, force_error_N: float, moment_error_Nm: float, scale_N: float) -> bool:
        """The wrench gave way: force error above ``wrench_tolerance`` |F|, or moment error
        above ``wrench_tolerance`` |F| l (l = ``moment_scale_m``); |F| at least 1 N."""
        return wrench_gave_way(force_error_N, moment_error_Nm, scale_N, self.wrench_tolerance,
                               self.options.moment_scale_m)

    def _violation(self, qp, x: np.ndarray) -> float:
        """Largest constraint violation in scaled units (fraction of |F| for force rows, of
        the limit for torque rows)."""
        worst = max_violation(qp.C, qp.l, qp.u, np.ascontiguousarray(x))
        if self.options.kind == "cone":
            xs = to_local(x.reshape(-1, 3), qp.frames)
            cone = np.sqrt(xs[:, 0] ** 2 + xs[:, 1] ** 2) - qp.mu * xs[:, 2]
            worst = max(worst, float(cone.max()))
        if qp.A_eq is not None:
            worst = max(worst, float(np.max(np.abs(qp.A_eq @ x - qp.b_eq))))
        return worst

    def _failed(self, problem: ContactProblem, reference: np.ndarray, start: float,
                info: dict) -> Distribution:
        """Never NaN: the closed form (alpha, 3) [N, world] moved into the distributor's own
        friction constraint in each contact frame (:func:`enforce_constraints`: the pyramid
        of qp-pyramid, the cone of socp-cone; qp-unilateral's the cone as well) and normal
        bound (zero forces if even that is not finite: a wrench beyond floating point),
        marked FAILED."""
        opts = self.options
        mu, fmin = opts.friction_coefficient(problem), opts.min_normal_force(problem)
        with np.errstate(invalid="ignore", over="ignore"):
            if opts.kind == "pyramid":
                forces = enforce_constraints(reference, opts, mu, fmin, problem.contact_frames)
            else:  # the cone (qp-unilateral has no friction rows: the cone is within them)
                forces = clip_to_constraints(reference, mu, fmin, problem.contact_frames)
        if not np.isfinite(forces).all():
            forces = np.zeros_like(reference)
            info["nonfinite_reference"] = True
        return Distribution(forces, DistributionStatus.FAILED, time.perf_counter() - start, info)
