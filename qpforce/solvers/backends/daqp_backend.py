"""Fast path: DAQP (dual active set) on preallocated contiguous arrays."""

from __future__ import annotations

import numpy as np

from ..formulation import INF, QPData

DAQP_INF = 1e30
from .base import BackendResult, SolverSettings, stacked_bounds


class DAQPBackend:
    name = "daqp"
    supports_cones = False

    def __init__(self, settings: SolverSettings):
        import daqp

        self._daqp = daqp
        self.settings = settings
        self._sense: dict[tuple[int, int], np.ndarray] = {}

    def solve(self, qp: QPData) -> BackendResult:
        c, lo, hi, n_eq = stacked_bounds(qp)
        key = (c.shape[0], n_eq)
        sense = self._sense.get(key)
        if sense is None:
            sense = np.zeros(c.shape[0], dtype=np.intc)
            sense[:n_eq] = 5  # equality
            self._sense[key] = sense
        # DAQP's infinity is 1e30: map qpforce's 1e20 sentinels onto it
        hi = np.where(hi >= INF / 2, DAQP_INF, hi)
        lo = np.where(lo <= -INF / 2, -DAQP_INF, lo)
        x, _, exitflag, info = self._daqp.solve(
            np.ascontiguousarray(qp.H), np.ascontiguousarray(qp.g), np.ascontiguousarray(c),
            hi, lo, sense.copy())
        status = "optimal" if exitflag in (1, 2) else "failed"
        return BackendResult(np.asarray(x, dtype=float), status, int(info.get("iterations", 0)),
                             {"exitflag": int(exitflag)})
