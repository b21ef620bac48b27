"""The uniform path: any backend of ``qpsolvers`` by name, rebuilt every call (the yardstick
the fast paths are benchmarked against)."""

from __future__ import annotations

import numpy as np

from ..formulation import QPData
from .base import OSQP_EPS, BackendResult, SolverSettings, to_inequalities
from .clarabel_backend import clarabel_state

# per-solver keyword names for tolerances and iteration caps
_SOLVER_KWARGS = {
    # raise_error given: OSQP's status is read, and osqp >= 1 warns of its default otherwise
    "osqp": lambda s: {"eps_abs": max(s.eps_abs, OSQP_EPS), "eps_rel": 0.0, "polishing": False,
                       "max_iter": max(s.max_iter, 10000), "time_limit": 10 * s.time_limit_s,
                       "raise_error": False},
    "proxqp": lambda s: {"eps_abs": s.eps_abs, "eps_rel": 0.0, "max_iter": s.max_iter},
    # the clarabel fast path's tolerances and, as there, the refinement they need: with the
    # default refinement Clarabel stalled ("InsufficientProgress", not found) on feasible
    # problems
    "clarabel": lambda s: {"max_iter": s.max_iter, "time_limit": s.time_limit_s,
                           "tol_gap_abs": 1e-12, "tol_gap_rel": 1e-12, "tol_feas": 1e-12,
                           "tol_ktratio": 1e-10, "iterative_refinement_reltol": 1e-14,
                           "iterative_refinement_abstol": 1e-14,
                           "iterative_refinement_max_iter": 50},
    "daqp": lambda s: {"iter_limit": s.max_iter},
    "piqp": lambda s: {"eps_abs": s.eps_abs, "eps_rel": 1e-12, "max_iter": s.max_iter},
}


class QPSolversBackend:
    supports_cones = False

    def __init__(self, solver: str, settings: SolverSettings):
        import qpsolvers

        self._qpsolvers = qpsolvers
        self.solver = solver
        self.name = f"qpsolvers:{solver}"
        self.settings = settings
        self._kwargs = _SOLVER_KWARGS.get(solver, lambda s: {})(settings)
        import scipy.sparse as sp

        self._sp = sp
        self._sparse = solver in qpsolvers.sparse_solvers and solver not in qpsolvers.dense_solvers

    def solve(self, qp: QPData) -> BackendResult:
        g, h = to_inequalities(qp)
        p, a = qp.H, qp.A_eq
        if self._sparse:  # the solver only takes sparse matrices: convert here, not in qpsolvers
            p, g = self._sp.csc_matrix(p), self._sp.csc_matrix(g)
            a = None if a is None else self._sp.csc_matrix(a)
        problem = self._qpsolvers.Problem(p, qp.g, g, h, a, qp.b_eq)
        try:
            solution = self._qpsolvers.solve_problem(problem, solver=self.solver,
                                                     verbose=False, **self._kwargs)
        except Exception as exc:  # noqa: BLE001 - any backend error is a failed solve
            return BackendResult(None, "failed", 0, {"error": repr(exc)})
        x = solution.x
        if x is None or not np.all(np.isfinite(x)):
            return BackendResult(None, "failed", 0, {})
        if solution.found:
            return BackendResult(np.asarray(x, dtype=float), "optimal", 0, {})
        # qpsolvers finds only a Clarabel "Solved"; its "AlmostSolved" and capped iterates
        # are checked by their residuals as the direct Clarabel backend's (extras keep the
        # status; the other solvers' are not read here: failed)
        extras = solution.extras if isinstance(solution.extras, dict) else {}
        status = str(extras.get("status", ""))
        if self.solver == "clarabel" and clarabel_state(status) == "inaccurate":
            return BackendResult(np.asarray(x, dtype=float), "inaccurate", 0,
                                 {"backend_status": status})
        return BackendResult(None, "failed", 0, {"backend_status": status} if status else {})
