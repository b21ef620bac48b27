"""The casadi construction: one solver object per problem size, kept while it solves."""

import numpy as np
import pytest

from qpforce import ContactProblem, DistributionStatus, solvers

from ...helpers import double_support

pytest.importorskip("casadi")

COM = np.array([0.01, 0.0, 0.79])


def _problem(points: np.ndarray) -> ContactProblem:
    return ContactProblem(points, COM, [10.0, -5.0, 736.0], np.array([0.0, 0.0, 1.5]), mu=1.0)


@pytest.mark.parametrize("scale", [1e10, 1e150])
def test_a_failed_qpoases_solve_does_not_fail_the_next_problems_of_its_size(scale):
    """After one failed solve (points at 1e10 m: qpOASES at its working-set cap; 1e150 m:
    "QP is infeasible") the kept solver reported every later feasible problem of the same
    size infeasible or at its cap. The failed solver is dropped: the next problems get a
    new one and, bit for bit, the answers a new distributor gives (qpOASES hot-starts each
    solve from the last, so a sequence is compared with a sequence)."""
    feasible = _problem(double_support())
    distributor = solvers.make("qp-pyramid/casadi:qpoases", time_limit_s=1.0)
    assert distributor.distribute(feasible).status == DistributionStatus.OPTIMAL
    assert distributor.distribute(_problem(double_support() * scale)).status \
        == DistributionStatus.FAILED
    new = solvers.make("qp-pyramid/casadi:qpoases", time_limit_s=1.0)
    for _ in range(3):
        again, fresh = distributor.distribute(feasible), new.distribute(feasible)
        assert again.status == DistributionStatus.OPTIMAL, again.info
        np.testing.assert_array_equal(again.forces_in_world, fresh.forces_in_world)


@pytest.mark.parametrize("plugin", ["qpoases", "osqp", "proxqp", "daqp"])
def test_a_solver_that_solves_is_kept(plugin):
    """Only a failure rebuilds: successful solves reuse one solver object per size."""
    distributor = solvers.make(f"qp-pyramid/casadi:{plugin}", time_limit_s=1.0)
    problems = [_problem(double_support(x0=0.01 * i)) for i in range(3)]
    kept = None
    for problem in problems:
        assert distributor.distribute(problem).status == DistributionStatus.OPTIMAL
        solver = distributor.backend._solvers[(24, 40)]
        assert kept is None or solver is kept
        kept = solver
