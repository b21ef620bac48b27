"""Fast path: proxsuite's dense ProxQP object, built once per problem size, updated and
warm-started from the previous solution every tick."""

from __future__ import annotations

import numpy as np

from ..formulation import QPData
from .base import BackendResult, SolverSettings


class ProxQPBackend:
    name = "proxqp"
    supports_cones = False

    def __init__(self, settings: SolverSettings):
        import proxsuite

        self._proxsuite = proxsuite
        self.settings = settings
        self._workspaces: dict[tuple[int, int, int], object] = {}
        self._constraints: dict[tuple[int, int, int], tuple] = {}

    def solve(self, qp: QPData) -> BackendResult:
        px = self._proxsuite.proxqp
        n_eq = 0 if qp.A_eq is None else qp.A_eq.shape[0]
        key = (qp.n, n_eq, qp.C.shape[0])
        solver = self._workspaces.get(key)
        if solver is None:
            solver = self._new_workspace(qp, key)
        else:
            previous = self._constraints[key]
            same_constraints = previous[0] is qp.C and previous[1] is qp.l \
                and previous[2] is qp.u
            if same_constraints:
                # the friction rows come from a cache: same objects, so only H and g change
                solver.update(H=qp.H, g=qp.g, A=qp.A_eq, b=qp.b_eq)
            else:
                solver.update(qp.H, qp.g, qp.A_eq, qp.b_eq, qp.C, qp.l, qp.u)
                self._constraints[key] = (qp.C, qp.l, qp.u)
            solver.solve()
            solved = solver.results.info.status == px.QPSolverOutput.PROXQP_SOLVED
            if not solved or (self.settings.warm_start and not same_constraints
                              and not _complementary(solver.results, qp)):
                # a warm start from a distant solution can end in a false infeasibility
                # report, and after a bound moved it can stop at once at the old solution
                # (its residuals do not test complementarity): retry once from scratch
                guess = solver.settings.initial_guess  # the warm_start option's
                solver.settings.initial_guess = px.InitialGuess.NO_INITIAL_GUESS
                solver.solve()
                solver.settings.initial_guess = guess
                if solver.results.info.status != px.QPSolverOutput.PROXQP_SOLVED:
                    # an updated workspace keeps state that a cold start does not reset:
                    # it reported feasible problems primal infeasible that a new one solves
                    solver = self._new_workspace(qp, key)
        info = solver.results.info
        if info.status == px.QPSolverOutput.PROXQP_SOLVED:
            status = "optimal"
        elif info.status == px.QPSolverOutput.PROXQP_MAX_ITER_REACHED:
            status = "inaccurate"
        else:
            status = "failed"
        x = np.array(solver.results.x)
        return BackendResult(x, status, int(info.iter), {"backend_status": str(info.status)})

    def _new_workspace(self, qp: QPData, key: tuple[int, int, int]):
        """A ProxQP workspace for ``qp``'s size, set up on ``qp`` and solved from scratch
        (kept under ``key`` for the next solves of that size, warm-started)."""
        px = self._proxsuite.proxqp
        n_eq = 0 if qp.A_eq is None else qp.A_eq.shape[0]
        solver = px.dense.QP(qp.n, n_eq, qp.C.shape[0])
        solver.settings.eps_abs = self.settings.eps_abs
        solver.settings.eps_rel = 0.0
        solver.settings.max_iter = self.settings.max_iter
        solver.settings.verbose = False
        # the default certificate threshold (1e-4) reported a feasible problem (x = 0 is
        # always feasible here) primal infeasible with the wrench weight's large Hessian
        solver.settings.eps_primal_inf = 1e-6
        solver.settings.eps_dual_inf = 1e-6
        solver.init(qp.H, qp.g, qp.A_eq, qp.b_eq, qp.C, qp.l, qp.u)
        solver.solve()
        # only after a first solve: warm-starting from a missing result crashes proxsuite
        if self.settings.warm_start:
            solver.settings.initial_guess = px.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        self._workspaces[key] = solver
        self._constraints[key] = (qp.C, qp.l, qp.u)
        return solver


COMPLEMENTARITY_TOLERANCE = 1e-6
"""A solution's largest |z_i| times its row's distance from the bound z_i holds it at,
relative to 1 + max |z| (a solved QP: about the primal tolerance times |z|)."""


def _complementary(results, qp: QPData) -> bool:
    """Whether ProxQP's multipliers are complementary to its solution: a multiplier that
    holds a row at a bound the row no longer touches (the bound moved since a warm start)
    leaves the residuals ProxQP stops on at zero and the solution the old one."""
    z = np.asarray(results.z)
    if not len(z):
        return True
    cx = qp.C @ np.asarray(results.x)
    with np.errstate(invalid="ignore"):  # 0 x an infinite bound: no gap (NaN, skipped)
        gap = np.maximum(-z, 0.0) * (cx - qp.l) + np.maximum(z, 0.0) * (qp.u - cx)
        largest = np.nanmax(np.where(np.isnan(gap), 0.0, gap), initial=0.0)
    return bool(largest <= COMPLEMENTARITY_TOLERANCE * (1.0 + np.abs(z).max()))
