"""Backend interface: solve one scaled :class:`~qpforce.solvers.formulation.QPData`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..formulation import INF, QPData


@dataclass
class BackendResult:
    """x (scaled forces) or None, a status (``optimal``, ``inaccurate``, ``failed``), the
    iteration count and backend details."""

    x: np.ndarray | None
    status: str
    iterations: int = 0
    info: dict = field(default_factory=dict)


#: OSQP (ADMM, first order) needs thousands of iterations for 1e-9 on these problems (the
#: wrench weight makes H span 3e2..6e5); 1e-7 on the scaled forces is reached in hundreds and
#: is still 1e-7 of |F|.
OSQP_EPS = 1e-7


@dataclass(frozen=True)
class SolverSettings:
    """Caps and tolerances shared by every backend."""

    max_iter: int = 500
    time_limit_s: float = 0.005
    eps_abs: float = 1e-9
    warm_start: bool = True


def to_inequalities(qp: QPData) -> tuple[np.ndarray, np.ndarray]:
    """G x <= h from l <= C x <= u, dropping infinite sides."""
    upper = qp.u < INF / 2
    lower = qp.l > -INF / 2
    g = np.vstack([qp.C[upper], -qp.C[lower]])
    h = np.concatenate([qp.u[upper], -qp.l[lower]])
    return g, h


def stacked_bounds(qp: QPData) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """(C_all, l_all, u_all, n_eq): equality rows first (l = u), then the inequalities."""
    if qp.A_eq is None:
        return qp.C, qp.l, qp.u, 0
    c = np.vstack([qp.A_eq, qp.C])
    return c, np.concatenate([qp.b_eq, qp.l]), np.concatenate([qp.b_eq, qp.u]), len(qp.b_eq)
