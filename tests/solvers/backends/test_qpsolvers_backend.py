"""The qpsolvers yardstick: each backend rebuilt every call, settings as the fast paths'."""

import pytest

from qpforce import ContactProblem, DistributionStatus, solvers
from qpforce.solvers.backends import available_backends


@pytest.mark.skipif(not available_backends().get("qpsolvers:clarabel"),
                    reason="qpsolvers' clarabel is not installed")
def test_qpsolvers_clarabel_solves_a_feasible_problem_the_fast_path_solves():
    # one sole, the wrench that of forces inside the pyramid: with the fast path's tight
    # tolerances but the default refinement Clarabel stopped at AlmostSolved (not found)
    points = [[0.318, 0.032, 0.0], [0.227, 0.005, 0.0], [0.196, 0.113, 0.0],
              [0.287, 0.14, 0.0]]
    problem = ContactProblem(points, [0.257, 0.073, 0.8], [-1.8, 41.8, 700.0],
                             [10.5, -17.5, 1.5], mu=0.6)
    fast = solvers.make("qp-unilateral/clarabel", time_limit_s=1.0).distribute(problem)
    yardstick = solvers.make("qp-unilateral/qpsolvers:clarabel",
                             time_limit_s=1.0).distribute(problem)
    assert fast.status == DistributionStatus.OPTIMAL
    assert yardstick.status == DistributionStatus.OPTIMAL, yardstick.info
    assert abs(yardstick.forces_in_world - fast.forces_in_world).max() <= 1e-6 * 700.0
