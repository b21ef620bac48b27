"""Clarabel (interior point): the exact second-order friction cone ||f_t|| <= mu f_z, and
the QP formulations too. Data laid out as A x + s = b, s in K."""

from __future__ import annotations

import numpy as np

from ..formulation import INF, QPData
from .base import BackendResult, SolverSettings

INACCURATE_STATUSES = ("AlmostSolved", "MaxIterations", "MaxTime", "InsufficientProgress")
"""Clarabel's statuses that end with an iterate to check by its residuals (``inaccurate``):
"almost solved" to reduced tolerances, or stopped at a cap or a stall."""


def clarabel_state(status: str) -> str:
    """``optimal``, ``inaccurate`` or ``failed`` for Clarabel's status text (``str`` of a
    ``clarabel.SolverStatus``), whichever path called it (here or through qpsolvers)."""
    if status == "Solved":
        return "optimal"
    if any(k in status for k in INACCURATE_STATUSES):
        return "inaccurate"
    return "failed"


class ClarabelBackend:
    name = "clarabel"
    supports_cones = True

    def __init__(self, settings: SolverSettings, cones: bool = False):
        import clarabel
        import scipy.sparse as sp

        self._clarabel = clarabel
        self._sp = sp
        self.settings = settings
        self.cones = cones
        s = clarabel.DefaultSettings()
        s.verbose = False
        s.max_iter = max(settings.max_iter, 50)
        s.time_limit = max(settings.time_limit_s * 10, 0.1)  # not the real-time path
        # tight: with the wrench weight the objective is O(1e4); 1e-10 left 5e-5 |F| errors
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = 1e-12
        s.tol_ktratio = 1e-10
        # at these tolerances the default refinement stalls ("InsufficientProgress") on
        # ill-conditioned multi-contact problems (hands on a wall): refine further
        s.iterative_refinement_reltol = s.iterative_refinement_abstol = 1e-14
        s.iterative_refinement_max_iter = 50
        self._clarabel_settings = s

    def solve(self, qp: QPData) -> BackendResult:
        sp, cl = self._sp, self._clarabel
        n = qp.n
        blocks, rhs, cones = [], [], []
        if qp.A_eq is not None:
            blocks.append(qp.A_eq)
            rhs.append(qp.b_eq)
            cones.append(cl.ZeroConeT(len(qp.b_eq)))
        upper = qp.u < INF / 2
        lower = qp.l > -INF / 2
        n_nonneg = int(upper.sum() + lower.sum())
        blocks += [qp.C[upper], -qp.C[lower]]
        rhs += [qp.u[upper], -qp.l[lower]]
        if n_nonneg:
            cones.append(cl.NonnegativeConeT(n_nonneg))
        if self.cones:
            for j in range(qp.n_points):
                # (mu n . f, t1 . f, t2 . f) in the second-order cone, n = world z by default
                local = np.diag([-1.0, -1.0, -qp.mu])[[2, 0, 1]]
                a = np.zeros((3, n))
                a[:, 3 * j:3 * j + 3] = local if qp.frames is None else local @ qp.frames[j].T
                blocks.append(a)
                rhs.append(np.zeros(3))
                cones.append(cl.SecondOrderConeT(3))
        a_all = sp.csc_matrix(np.vstack(blocks))
        b_all = np.concatenate(rhs)
        p = sp.csc_matrix(np.triu(qp.H))
        solver = cl.DefaultSolver(p, qp.g, a_all, b_all, cones, self._clarabel_settings)
        sol = solver.solve()
        status = str(sol.status)
        state = clarabel_state(status)
        x = np.array(sol.x, dtype=float)
        if not np.all(np.isfinite(x)):
            x, state = None, "failed"
        return BackendResult(x, state, int(sol.iterations), {"backend_status": status})
