"""The ProxQP fast path: persistent workspaces per problem size, warm-started."""

import numpy as np
import pytest

from qpforce import ContactProblem, DistributionStatus, solvers
from qpforce.solvers.support import SupportPolygon

from ...helpers import double_support

pytest.importorskip("proxsuite")


def mixed_contact_sets(count: int = 26, seed: int = 2) -> list[ContactProblem]:
    """Problems over changing contact sets (two feet, either foot, feet and two hands at
    0.9 m), frictions 0.2-1 and ZMPs over the support, as a walk with its hands out asks:
    one distributor sees sizes 8, 4 and 10 points in turn."""
    rng = np.random.default_rng(seed)
    problems = []
    for i in range(count):
        kind = i % 4
        points = (double_support(), double_support()[:4], double_support()[4:],
                  np.vstack([double_support(), [[0.3, 0.2, 0.9], [0.3, -0.2, 0.9]]]))[kind]
        force = np.r_[rng.normal(0, 100, 2), rng.uniform(300, 900)]
        com = np.r_[points[:, :2].mean(0) + rng.normal(0, 0.03, 2), 0.8]
        zmp = SupportPolygon.from_points(points).project(com[:2] + rng.normal(0, 0.06, 2))
        mu = float(rng.choice([0.2, 0.5, 1.0]))
        problems.append(ContactProblem(points, com, force, np.r_[0, 0, rng.normal(0, 3)],
                                       zmp if kind != 3 else None, mu=mu))
    return problems


def test_a_warm_workspace_solves_what_a_new_one_solves():
    """After a sequence of other contact sets a warm workspace reported the last problem
    primal infeasible, in about half the runs, also when retried cold, where a new
    distributor solves it at once: the retry now starts from a new workspace."""
    problems = mixed_contact_sets()
    runs = []
    for _ in range(12):
        warm = solvers.make("qp-pyramid/proxqp", time_limit_s=1.0)
        runs.append([warm.distribute(problem) for problem in problems])
    for i, problem in enumerate(problems):
        fresh = solvers.make("qp-pyramid/proxqp", time_limit_s=1.0).distribute(problem)
        scale = np.linalg.norm(problem.force_in_world)
        for run in runs:
            assert run[i].status != DistributionStatus.FAILED, (i, run[i].info)
            assert np.abs(run[i].forces_in_world - fresh.forces_in_world).max() <= 1e-5 * scale


def test_warm_start_false_stays_off_after_a_retry():
    """``warm_start=False``: a solve that stopped at its cap was retried cold and then left
    the workspace warm-starting from the previous result for every later solve."""
    import proxsuite

    warm = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
    distributor = solvers.make("qp-pyramid/proxqp", warm_start=False, max_iter=13)
    for problem in mixed_contact_sets(40):
        distributor.distribute(problem)
        guesses = [w.settings.initial_guess for w in distributor.backend._workspaces.values()]
        assert warm not in guesses
