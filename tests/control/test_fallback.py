"""The failure fallback alone: never NaN, the last good forces of the same support for a
bounded number of ticks, then the closed form clipped to the constraints; every failure
counted."""

import numpy as np
import pytest

from qpforce import ContactProblem, simulate, solvers
from qpforce.control.fallback import FailureFallback
from qpforce.scenarios import make_scenario
from qpforce.solvers import Distribution, DistributionStatus

from ..helpers import double_support

LEFT = ("left_foot",)


def problem(force=(0.0, 0.0, 736.0), zmp=(0.02, 0.0)):
    return ContactProblem(double_support(), [0.01, 0.0, 0.79], list(force), np.zeros(3),
                          np.array(zmp), mu=0.5)


def test_usable_rejects_failures_and_nonfinite_forces():
    good = Distribution(np.ones((8, 3)), DistributionStatus.OPTIMAL)
    assert FailureFallback.usable(good)
    assert not FailureFallback.usable(Distribution(np.ones((8, 3)), DistributionStatus.FAILED))
    assert not FailureFallback.usable(Distribution(np.full((8, 3), np.nan)))


def test_last_good_forces_are_reused_for_at_most_fallback_ticks():
    fb = FailureFallback(mu=0.5, min_point_normal_force_N=0.0, fallback_ticks=3)
    last = np.full((8, 3), 7.0)
    fb.remember(LEFT, last)
    for _ in range(3):
        out = fb.replace(LEFT, problem())
        assert out.status == DistributionStatus.FALLBACK
        np.testing.assert_array_equal(out.forces_in_world, last)
    closed = fb.replace(LEFT, problem())  # the 4th: the closed form, not the stale forces
    assert not np.allclose(closed.forces_in_world, last)
    assert fb.solver_failures == 4 and fb.fallbacks == 4


def test_another_support_set_gets_the_closed_form_inside_the_cone():
    fb = FailureFallback(mu=0.5, min_point_normal_force_N=5.0, fallback_ticks=20)
    fb.remember(LEFT, np.full((8, 3), 7.0))
    p = problem(force=(300.0, 0.0, 736.0))  # |F_xy| / F_z = 0.41 < mu, but per point ...
    out = fb.replace(("right_foot",), p).forces_in_world
    assert np.all(np.isfinite(out))
    assert np.all(out[:, 2] >= 5.0 - 1e-9)
    assert np.all(np.hypot(out[:, 0], out[:, 1]) <= 0.5 * out[:, 2] + 1e-9)
    # independent of the fallback: the closed form on the same problem, before clipping
    ref = solvers.make("pinv").distribute(p).forces_in_world
    assert np.allclose(out.sum(axis=0)[2], ref.sum(axis=0)[2], rtol=0.05)


def test_a_remembered_success_resets_the_count():
    fb = FailureFallback(0.5, 0.0, fallback_ticks=1)
    fb.remember(LEFT, np.full((8, 3), 7.0))
    fb.replace(LEFT, problem())
    fb.remember(LEFT, np.full((8, 3), 9.0))
    np.testing.assert_array_equal(fb.replace(LEFT, problem()).forces_in_world, 9.0)


def test_relaxed_distributions_are_applied_and_counted(model1):
    """A RELAXED distribution is valid forces: the loop applies it (no fallback) and counts
    it. The slippery push squat asks the friction-aware QP for more than the cone gives."""
    from qpforce import ControllerConfig, Push, simulate
    from qpforce.control.gains import STIFF_GAINS
    from qpforce.scenarios import make_scenario

    config = ControllerConfig(gains=STIFF_GAINS, mu=0.1)
    # a generous time limit: the 5 ms default can be hit on a loaded test machine, and a
    # timed-out solve is a counted failure, which this test is not about
    log = simulate(model1, make_scenario("squat"), solvers.make("socp-cone", time_limit_s=1.0),
                   3.5,
                   base_config=config, pushes=[Push(3.0, (200.0, 0.0, 0.0), 0.1)], mu=0.1)
    assert log.counters["wrench_relaxations"] > 0
    assert log.counters["fallbacks"] == 0 and log.counters["solver_failures"] == 0
    pinv = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.5)
    assert pinv.counters["wrench_relaxations"] == 0


def _distributor(answer):
    from qpforce.solvers.interface import DistributorBase

    class Custom(DistributorBase):
        name = "custom"

        def distribute(self, problem):
            return answer(problem)

    return Custom()


@pytest.mark.parametrize("answer, counted", [
    (lambda p: solvers.make("pinv").distribute(p).forces_in_world, True),  # not a Distribution
    (lambda p: (_ for _ in ()).throw(RuntimeError("boom")), True),          # a bug of its own
    (lambda p: Distribution(solvers.make("pinv").distribute(p).forces_in_world + 1j), True),
    (lambda p: Distribution(solvers.make("pinv").distribute(p).forces_in_world
                            .astype(np.float32)), False),                  # float32: converted
    (lambda p: Distribution(solvers.make("pinv").distribute(p).forces_in_world.tolist(),
                            solve_time_s=None), False),                    # a list, no time
])
def test_a_users_distributor_that_misbehaves_is_counted_or_converted(model1, answer, counted):
    """A distributor of the user's that returns the wrong kind of answer or raises: the run
    goes on with finite torques, the unusable ticks counted as failures (and said once);
    float32 or list forces are used as floats."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        log = simulate(model1, make_scenario("squat"), _distributor(answer), 0.1)
    assert np.all(np.isfinite(log["torques"])) and not log.fell
    assert (log.counters["solver_failures"] == log.n) is counted
    assert (log.counters["solver_failures"] == 0) is not counted
    said = [w for w in caught if "counted as solver failures" in str(w.message)]
    assert len(said) == (1 if counted else 0)
    if not counted:  # the same forces as pinv's own: the same run
        ref = simulate(model1, make_scenario("squat"), solvers.make("pinv"), 0.1)
        assert np.allclose(log["torques"], ref["torques"], atol=1e-3)


def test_an_iterate_at_its_cap_is_inaccurate_not_relaxed_and_counted(model1):
    """DAQP stopped after one iteration missed the wrench and was reported RELAXED ("the
    constraints did not allow it"), though the problem solves OPTIMAL without the cap: it
    is INACCURATE, with its errors in info, and the controller counts it."""
    from qpforce.solvers import ContactProblem, DistributionStatus

    feet = np.array([[0.1, 0.1, 0], [0.1, -0.1, 0], [-0.1, 0.1, 0], [-0.1, -0.1, 0]], float)
    problem = ContactProblem(feet, [0.01, 0, 0.79], [60, 40, 736], [0, 0, 2], [0.07, 0.07],
                             mu=0.5)
    capped = solvers.make("qp-pyramid/daqp", max_iter=1).distribute(problem)
    assert capped.status == DistributionStatus.INACCURATE, capped.status
    assert capped.info["force_error_N"] > 1e-3 * np.linalg.norm([60, 40, 736])
    assert solvers.make("qp-pyramid/daqp").distribute(problem).status == \
        DistributionStatus.OPTIMAL
    from qpforce import simulate
    from qpforce.scenarios import make_scenario

    def inaccurate(p):  # the closed form's forces, reported as a capped iterate
        return Distribution(solvers.make("pinv").distribute(p).forces_in_world,
                            DistributionStatus.INACCURATE)

    log = simulate(model1, make_scenario("squat"), _distributor(inaccurate), 0.05)
    assert log.counters["inaccurate_solves"] == 50  # one a tick, applied (no fallback)
    assert log.counters["fallbacks"] == log.counters["wrench_relaxations"] == 0


def test_a_com_below_the_feet_is_a_counted_pinv_failure_with_finite_torques(model1):
    """A robot upside down on its soles (its CoM 0.79 m under them): pinv refuses the ZMP
    formulation with a typed error, the controller counts the failure and applies the
    fallback's finite torques; a QP distributes the same problem without a failure."""
    from qpforce.control.balance import BalanceController
    from qpforce.control.state import RobotState

    squat = make_scenario("squat")
    q, v = squat.initial_state(model1)
    q = q.copy()
    q[2], q[3:7] = -q[2], (1.0, 0.0, 0.0, 0.0)  # turned about x, the soles kept at z = 0
    for name, failures in (("pinv", 1), ("qp-pyramid", 0)):
        controller = BalanceController(model1, solvers.make(name))
        tau = controller.compute(RobotState(q, v, 0.0), squat.reference(0.0))
        assert controller.kin.com[2] < controller.kin.site_positions[:, 2].min() - 0.7
        assert np.all(np.isfinite(tau))
        assert controller.fallback.solver_failures == failures, name
