"""The distributor API's ContactProblem: what it accepts and what it refuses."""

import numpy as np
import pytest

from qpforce import ContactProblem, solvers

from ..helpers import double_support

COM = np.array([0.0, 0.0, 0.8])
F = np.array([0.0, 0.0, 736.0])


@pytest.mark.parametrize("value", [np.int64(1), np.int32(0), np.float32(0.5), 1, 0.5])
def test_numpy_numbers_are_numbers_for_mu_and_the_normal_bound(value):
    problem = ContactProblem(double_support(), COM, F, mu=value, min_normal_force_N=value)
    assert problem.mu == float(value) and type(problem.mu) is float
    assert problem.min_normal_force_N == float(value)
    assert solvers.make("qp-unilateral/daqp").distribute(problem).status.name == "OPTIMAL"
