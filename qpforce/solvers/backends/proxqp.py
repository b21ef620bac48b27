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
        else:
            previous = self._constraints[key]
            if previous[0] is qp.C and previous[1] is qp.l and previous[2] is qp.u:
                # the friction rows come from a cache: same objects, so only H and g change
                solver.update(H=qp.H, g=qp.g, A=qp.A_eq, b=qp.b_eq)
            else:
                solver.update(qp.H, qp.g, qp.A_eq, qp.b_eq, qp.C, qp.l, qp.u)
                self._constraints[key] = (qp.C, qp.l, qp.u)
            solver.solve()
            if solver.results.info.status != px.QPSolverOutput.PROXQP_SOLVED:
                # a warm start from a distant solution can end in a false infeasibility
                # report: retry once from scratch
                solver.settings.initial_guess = px.InitialGuess.NO_INITIAL_GUESS
                solver.solve()
                solver.settings.initial_guess = px.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        info = solver.results.info
        if info.status == px.QPSolverOutput.PROXQP_SOLVED:
            status = "optimal"
        elif info.status == px.QPSolverOutput.PROXQP_MAX_ITER_REACHED:
            status = "inaccurate"
        else:
            status = "failed"
        x = np.array(solver.results.x)
        return BackendResult(x, status, int(info.iter), {"backend_status": str(info.status)})
