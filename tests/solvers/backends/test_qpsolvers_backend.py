"""The qpsolvers path: a Clarabel answer qpsolvers does not call "found" is read by its status,
its settings as the fast path's."""

import warnings

import numpy as np
import pytest

from qpforce import ContactProblem, DistributionStatus, solvers
from qpforce.solvers.backends import available_backends
from qpforce.solvers.backends.clarabel_backend import INACCURATE_STATUSES, clarabel_state

from ...helpers import double_support

qpsolvers = pytest.importorskip("qpsolvers")
pytest.importorskip("clarabel")

COM = np.array([0.01, 0.0, 0.79])


def _problem(force) -> ContactProblem:
    return ContactProblem(double_support(), COM, force, np.zeros(3), np.array([0.02, 0.01]))


@pytest.mark.parametrize("name", ["qp-pyramid/qpsolvers:clarabel",
                                  "qp-unilateral/qpsolvers:clarabel"])
def test_an_almost_solved_clarabel_answer_is_inaccurate_and_checked(name):
    """Asked for 1e-9 N, Clarabel through qpsolvers ends "AlmostSolved", which qpsolvers
    reports as not found: the distribution was FAILED (the closed form clipped, a counted
    solver failure). It is INACCURATE, as the direct Clarabel backend reads that status:
    its iterate checked by its residuals and its wrench errors measured."""
    tiny = _problem([0.0, 0.0, 1e-9])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # qpsolvers warns of every status but "Solved"
        d = solvers.make(name, time_limit_s=1.0).distribute(tiny)
    assert d.status is not DistributionStatus.FAILED, d.info
    if d.status is not DistributionStatus.OPTIMAL:  # Clarabel 0.11: "AlmostSolved"
        assert d.status is DistributionStatus.INACCURATE
        assert d.info["backend_status"] in INACCURATE_STATUSES
    assert d.info["max_violation"] <= 1e-4
    residual = d.wrench_residual(tiny)
    assert d.info["force_error_N"] == pytest.approx(np.linalg.norm(residual[:3]), abs=1e-12)
    ok = solvers.make(name, time_limit_s=1.0).distribute(_problem([0.0, 0.0, 736.0]))
    assert ok.status is DistributionStatus.OPTIMAL


@pytest.mark.parametrize("status, state", [("AlmostSolved", "inaccurate"),
                                           ("MaxIterations", "inaccurate"),
                                           ("PrimalInfeasible", "failed")])
def test_a_not_found_clarabel_status_maps_as_the_direct_backends(monkeypatch, status, state):
    """qpsolvers keeps Clarabel's status in ``extras``: "almost solved" and a cap give an
    iterate to check, an infeasibility fails; a not-found answer of another solver fails."""
    assert clarabel_state(status) == state
    distributor = solvers.make("qp-pyramid/qpsolvers:clarabel")
    backend = distributor.backend
    qp = distributor.formulate(_problem([0.0, 0.0, 736.0]))

    def not_found(problem, **kwargs):
        return qpsolvers.Solution(problem, extras={"status": status}, found=False,
                                  x=np.zeros(qp.n))

    monkeypatch.setattr(backend._qpsolvers, "solve_problem", not_found)
    result = backend.solve(qp)
    assert result.status == state and result.info == {"backend_status": status}
    assert (result.x is not None) == (state == "inaccurate")
    backend.solver = "osqp"  # not read for another solver: failed
    assert backend.solve(qp).status == "failed"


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


def test_osqp_through_qpsolvers_warns_of_nothing():
    """osqp >= 1 warns that its raise_error default will change unless it is given (a
    PendingDeprecationWarning once per process, in every user's run): it is given."""
    pytest.importorskip("osqp")
    with warnings.catch_warnings(record=True) as caught:  # "error" would be caught inside
        warnings.simplefilter("always")
        result = solvers.make("qp-pyramid/qpsolvers:osqp").distribute(_problem([0, 0, 700.0]))
    assert [str(w.message) for w in caught] == []
    assert result.status is DistributionStatus.OPTIMAL
