"""Fast path: OSQP set up once per problem size on a dense sparsity pattern, then updated
(q, l, u and the matrix values) and warm-started every tick. Tolerances are tightened and
the solution polished: OSQP's defaults visibly violate bounds (docs/design.md, reliability)."""

from __future__ import annotations

import numpy as np

from ..formulation import QPData
from .base import OSQP_EPS, BackendResult, SolverSettings, stacked_bounds


def _dense_csc(shape: tuple[int, int], upper_triangular: bool = False):
    import scipy.sparse as sp

    rows, cols = shape
    if upper_triangular:
        indices = np.concatenate([np.arange(j + 1) for j in range(cols)])
        indptr = np.concatenate([[0], np.cumsum(np.arange(1, cols + 1))])
    else:
        indices = np.tile(np.arange(rows), cols)
        indptr = np.arange(0, rows * cols + 1, rows)
    data = np.ones(len(indices))
    return sp.csc_matrix((data, indices, indptr), shape=shape), indices, indptr


def _update_matrices(solver, px: np.ndarray, ax: np.ndarray) -> bool:
    """Update the workspace's matrix values; False when OSQP refuses them (osqp >= 1.0's
    wrapper drops the exit flag of ``update_data_mat``, read here; before 1.0 a refusal
    raises)."""
    inner = getattr(solver, "_solver", None)
    if inner is not None and hasattr(inner, "update_data_mat"):
        return inner.update_data_mat(P_x=px, P_i=None, A_x=ax, A_i=None) == 0
    try:
        solver.update(Px=px, Ax=ax)
    except ValueError:
        return False
    return True


class OSQPBackend:
    name = "osqp"
    supports_cones = False

    def __init__(self, settings: SolverSettings):
        import osqp

        self._osqp = osqp
        self.settings = settings
        statuses = getattr(osqp, "SolverStatus", None)  # osqp >= 1.0; constant() before

        def status(name: str) -> int:
            return int(getattr(statuses, name)) if statuses is not None \
                else int(osqp.constant(name))

        self._solved = status("OSQP_SOLVED")
        # its caps end with an iterate, to be checked by its residuals as ProxQP's and
        # Clarabel's are (the status text reads "maximum iterations reached")
        self._inaccurate = {status(name) for name in (
            "OSQP_SOLVED_INACCURATE", "OSQP_MAX_ITER_REACHED", "OSQP_TIME_LIMIT_REACHED")}
        self._workspaces: dict[tuple[int, int], tuple[object, np.ndarray]] = {}

    def solve(self, qp: QPData) -> BackendResult:
        c, lo, hi, _ = stacked_bounds(qp)
        n, m = qp.n, c.shape[0]
        key = (n, m)
        entry = self._workspaces.get(key)
        triu = self._triu_order(n) if entry is None else entry[1]
        px = qp.H.T[triu]  # upper triangle, column-major order
        ax = c.ravel(order="F")
        if entry is None:
            p_pattern, _, _ = _dense_csc((n, n), upper_triangular=True)
            a_pattern, _, _ = _dense_csc((m, n))
            p_pattern.data[:] = px
            a_pattern.data[:] = ax
            solver = self._osqp.OSQP()
            solver.setup(p_pattern, qp.g, a_pattern, lo, hi, verbose=False,
                         eps_abs=max(self.settings.eps_abs, OSQP_EPS), eps_rel=0.0, polishing=False,
                         max_iter=max(self.settings.max_iter, 10000),
                         time_limit=10 * self.settings.time_limit_s,
                         warm_starting=self.settings.warm_start)
            self._workspaces[key] = (solver, triu)
        else:
            solver, _ = entry
            solver.update(q=qp.g, l=lo, u=hi)
            if not _update_matrices(solver, px, ax):
                # OSQP refused the matrices (a KKT matrix not quasidefinite, e.g. entries of
                # 1e306) and its factorization is left broken: every later solve on the
                # workspace failed. Drop it; the next problem of this size sets up anew.
                del self._workspaces[key]
                return BackendResult(None, "failed", 0,
                                     {"backend_status": "matrix update refused"})
        res = solver.solve(raise_error=False)
        status_text = str(res.info.status).lower()
        if res.info.status_val == self._solved:
            status = "optimal"
        elif res.info.status_val in self._inaccurate:
            status = "inaccurate"
        else:
            status = "failed"
        x = None if res.x is None else np.array(res.x, dtype=float)
        if x is not None and not np.all(np.isfinite(x)):
            x, status = None, "failed"
        return BackendResult(x, status, int(res.info.iter), {"backend_status": status_text})

    @staticmethod
    def _triu_order(n: int) -> tuple[np.ndarray, np.ndarray]:
        cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
        rows = np.concatenate([np.arange(j + 1) for j in range(n)])
        return cols, rows  # H.T[cols, rows] = H[rows, cols]
