"""Contact-force distributors: the paper's closed form and (later) QP/SOCP formulations.

>>> from qpforce import solvers
>>> solvers.available()
['pinv']
>>> d = solvers.make("pinv")
"""

from __future__ import annotations

from .pinv import (
    ClosedFormDistributor,
    closed_form_forces,
    distribution_matrix,
    moment_distribution_matrix,
    right_pseudo_inverse,
)
from .problem import ContactProblem, Distribution, DistributionStatus
from .registry import Distributor, available, entries, make, register

register("pinv", ClosedFormDistributor,
         "paper's closed form: right pseudo-inverse through the ZMP (eqs. 9-11, 16-18)")

__all__ = [
    "ClosedFormDistributor", "ContactProblem", "Distribution", "DistributionStatus",
    "Distributor", "available", "closed_form_forces", "distribution_matrix", "entries", "make",
    "moment_distribution_matrix", "register", "right_pseudo_inverse",
]
