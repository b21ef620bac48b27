"""The OSQP fast path: one workspace per problem size, updated every call."""

import numpy as np
import pytest

from qpforce import ContactProblem, DistributionStatus, solvers

from ...helpers import double_support

pytest.importorskip("osqp")


def test_a_refused_update_does_not_break_the_workspace():
    # points at 1e150 m put 1e306 in the Hessian: OSQP refuses the update ("KKT matrix is
    # not quasidefinite") and left the workspace's factorization broken, every later solve
    # of that size ending at the iteration cap
    sole = double_support()[:4]
    good = ContactProblem(sole, [0.02, 0.055, 0.8], [10.0, 0.0, 700.0])
    extreme = ContactProblem(sole * 1e150, [0.0, 0.0, 1e150], [0.0, 0.0, 700.0])
    distributor = solvers.make("qp-pyramid/osqp", time_limit_s=1.0)
    first = distributor.distribute(good)
    assert first.status == DistributionStatus.OPTIMAL
    failed = distributor.distribute(extreme)
    assert failed.status == DistributionStatus.FAILED
    assert np.isfinite(failed.forces_in_world).all()
    again = distributor.distribute(good)
    assert again.status == DistributionStatus.OPTIMAL, again.info
    assert np.abs(again.forces_in_world - first.forces_in_world).max() <= 1e-5 * 700.0
