"""An independent construction of the same QP through casadi's conic interface (plugins
qpoases, osqp, proxqp, daqp, qrqp, highs, ...), one solver object per problem size, rebuilt
after a failed solve: qpOASES keeps its working set and factorisation from one call to the
next, and after a failure (points at 1e10 m, a Cholesky breakdown) it reported every later
problem of that size infeasible or at its working-set cap."""

from __future__ import annotations

import contextlib
import os
import sys

import numpy as np

from ..formulation import QPData
from .base import OSQP_EPS, BackendResult, SolverSettings, stacked_bounds

_PLUGIN_OPTIONS = {
    "qpoases": lambda s: {"printLevel": "none", "error_on_fail": False, "nWSR": s.max_iter},
    "osqp": lambda s: {"osqp": {"verbose": False, "eps_abs": max(s.eps_abs, OSQP_EPS),
                                "eps_rel": 0.0, "polish": False,
                                "max_iter": max(s.max_iter, 10000)},
                       "error_on_fail": False},
    "proxqp": lambda s: {"proxqp": {"eps_abs": s.eps_abs, "max_iter": s.max_iter},
                         "error_on_fail": False},
    "daqp": lambda s: {"daqp": {"iter_limit": s.max_iter}, "error_on_fail": False},
}


@contextlib.contextmanager
def _quiet_stdout():
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class CasadiBackend:
    supports_cones = False

    def __init__(self, plugin: str, settings: SolverSettings):
        import casadi

        self._casadi = casadi
        self.plugin = plugin
        self.name = f"casadi:{plugin}"
        self.settings = settings
        self._options = _PLUGIN_OPTIONS.get(plugin, lambda s: {"error_on_fail": False})(settings)
        self._solvers: dict[tuple[int, int], object] = {}

    def solve(self, qp: QPData) -> BackendResult:
        ca = self._casadi
        c, lo, hi, _ = stacked_bounds(qp)
        key = (qp.n, c.shape[0])
        solver = self._solvers.get(key)
        if solver is None:
            structure = {"h": ca.Sparsity.dense(qp.n, qp.n), "a": ca.Sparsity.dense(*c.shape)}
            with _quiet_stdout():  # qpOASES prints a licence banner from C on creation
                solver = ca.conic("qpforce", self.plugin, structure, self._options)
            self._solvers[key] = solver
        try:
            out = solver(h=qp.H, g=qp.g, a=c, lba=lo, uba=hi)
        except RuntimeError as exc:
            del self._solvers[key]  # its internal state may be what failed
            return BackendResult(None, "failed", 0, {"error": str(exc)})
        stats = solver.stats()
        x = np.array(out["x"], dtype=float).reshape(-1)
        ok = bool(stats.get("success", False)) and np.all(np.isfinite(x))
        if not ok:  # the next solve of this size starts from a new solver
            del self._solvers[key]
        return BackendResult(x if ok else None, "optimal" if ok else "failed",
                             int(stats.get("iter_count", 0) or 0),
                             {"return_status": str(stats.get("return_status", ""))})
