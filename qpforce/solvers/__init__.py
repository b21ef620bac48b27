"""Contact-force distributors: the paper's closed form and (later) QP/SOCP formulations.

>>> from qpforce import solvers
>>> solvers.available()
['pinv', 'qp-pyramid', 'qp-unilateral', 'socp-cone']
>>> d = solvers.make("pinv")
"""

from __future__ import annotations

from functools import partial

from .interface import Distributor, DistributorBase
from .pinv import (
    ClosedFormDistributor,
    closed_form_forces,
    distribution_matrix,
    moment_distribution_matrix,
    right_pseudo_inverse,
)
from .problem import ContactProblem, Distribution, DistributionStatus
from .qp import QPDistributor
from .registry import available, entries, make, register

register("pinv", ClosedFormDistributor,
         "paper's closed form: right pseudo-inverse through the ZMP (eqs. 9-11, 16-18)")
_PYRAMID_ONLY = ("faces", "pyramid")  # the linearized pyramid's shape
register("qp-unilateral", partial(QPDistributor, "unilateral"),
         "QP: wrench fit + closed-form regularization, f_z >= f_min", _PYRAMID_ONLY)
register("qp-pyramid", partial(QPDistributor, "pyramid"),
         "QP: plus a linearized friction pyramid (faces, inner/outer)")
register("socp-cone", partial(QPDistributor, "cone"),
         "SOCP: the exact second-order friction cone |f_t| <= mu f_z (clarabel)",
         _PYRAMID_ONLY)

__all__ = [
    "ClosedFormDistributor", "ContactProblem", "Distribution", "DistributionStatus",
    "Distributor", "DistributorBase", "QPDistributor", "available", "closed_form_forces",
    "distribution_matrix", "entries", "make",
    "moment_distribution_matrix", "register", "right_pseudo_inverse",
]
