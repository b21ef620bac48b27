"""Fast path: DAQP (dual active set) on preallocated contiguous arrays."""

from __future__ import annotations

import numpy as np

from ..formulation import INF, QPData
from .base import BackendResult, SolverSettings, stacked_bounds

DAQP_INF = 1e30
DAQP_ITERATION_LIMIT = -4
"""DAQP's exit flag when it stopped at ``iter_limit`` (``SolverSettings.max_iter``)."""


class DAQPBackend:
    name = "daqp"
    supports_cones = False

    def __init__(self, settings: SolverSettings):
        import daqp

        self._daqp = daqp
        self.settings = settings
        self._last: tuple | None = None

    def solve(self, qp: QPData) -> BackendResult:
        if qp.A_eq is None and self._last is not None and self._last[0] is qp.C \
                and self._last[1] is qp.l and self._last[2] is qp.u:
            c, lo, hi, sense = self._last[3]  # cached friction rows: reuse the mapped bounds
        else:
            c, lo, hi, n_eq = stacked_bounds(qp)
            sense = np.zeros(c.shape[0], dtype=np.intc)
            sense[:n_eq] = 5  # equality
            # DAQP's infinity is 1e30: map qpforce's 1e20 sentinels onto it
            hi = np.where(hi >= INF / 2, DAQP_INF, hi)
            lo = np.where(lo <= -INF / 2, -DAQP_INF, lo)
            c = np.ascontiguousarray(c)
            if qp.A_eq is None:
                self._last = (qp.C, qp.l, qp.u, (c, lo, hi, sense))
        x, _, exitflag, info = self._daqp.solve(qp.H, qp.g, c, hi, lo, sense.copy(),
                                                iter_limit=self.settings.max_iter)
        # at its cap an iterate, to be checked by its residuals as the other caps' are
        status = "optimal" if exitflag in (1, 2) else \
            "inaccurate" if exitflag == DAQP_ITERATION_LIMIT else "failed"
        return BackendResult(np.asarray(x, dtype=float), status, int(info.get("iterations", 0)),
                             {"exitflag": int(exitflag)})
