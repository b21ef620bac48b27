"""Every distributor drives the same torque layer: the squat with QP/SOCP, slippery ground,
and solver failures in the loop (counted, never NaN)."""

import numpy as np
import pytest

from qpforce import ControllerConfig, Push, SolverError, simulate, solvers
from qpforce.analysis.metrics import compute_metrics
from qpforce.control.gains import STIFF_GAINS
from qpforce.scenarios import make_scenario
from qpforce.solvers import Distribution, DistributionStatus, DistributorBase


def test_squat_with_qp_pyramid_meets_the_bounds(model1):
    log = simulate(model1, make_scenario("squat"), solvers.make("qp-pyramid/daqp"), 10.0)
    m = compute_metrics(log)
    assert not m["fell"]
    for axis in "xyz":
        assert m["com_rms_m"][axis] <= 0.015
    assert m["torso_rms_rad"] <= 0.03 and m["zmp_inside_fraction"] == 1.0
    assert m["solver_failures"] == 0 and m["friction_violations"] == 0
    assert m["min_normal_force_N"] >= -1e-7


@pytest.mark.parametrize("name", ["qp-pyramid/proxqp", "socp-cone"])
def test_squat_short_with_other_backends(model1, name):
    log = simulate(model1, make_scenario("squat"), solvers.make(name), 3.0)
    m = compute_metrics(log)
    assert not m["fell"] and m["solver_failures"] == 0
    assert m["com_rms_m"]["z"] <= 0.015


def test_slippery_ground_cone_holds_where_pinv_slips(model1):
    """mu = 0.1 and a 200 N x 0.1 s push with the stiff gains: the requested horizontal force
    exceeds the cone. pinv asks for it anyway (violations, slip); socp-cone does not."""
    config = ControllerConfig(gains=STIFF_GAINS, mu=0.1)  # the controller knows the ground
    push = [Push(3.0, (200.0, 0.0, 0.0), 0.1)]
    runs = {}
    for name in ("pinv", "socp-cone"):
        log = simulate(model1, make_scenario("squat"), solvers.make(name), 5.0,
                       base_config=config, pushes=push, mu=0.1)
        runs[name] = compute_metrics(log)
    assert runs["pinv"]["friction_violations"] > 50
    assert runs["socp-cone"]["friction_violations"] == 0
    assert not runs["socp-cone"]["fell"]
    assert runs["socp-cone"]["foot_slip_m"] < 0.5 * runs["pinv"]["foot_slip_m"]


class FlakyDistributor(DistributorBase):
    """Fails every third call (raises) and every fifth (returns NaN): a broken solver."""

    name = "flaky"

    def __init__(self):
        self.inner = solvers.make("pinv")
        self.calls = 0

    def distribute(self, problem):
        self.calls += 1
        if self.calls % 3 == 0:
            raise SolverError("boom")
        out = self.inner.distribute(problem)
        if self.calls % 5 == 0:
            return Distribution(np.full_like(out.forces_in_world, np.nan))
        return out


def test_solver_failures_are_counted_never_nan(model1):
    log = simulate(model1, make_scenario("squat"), FlakyDistributor(), 2.0)
    m = compute_metrics(log)
    assert not m["fell"]
    assert np.all(np.isfinite(log["torques"]))
    assert m["solver_failures"] >= 2000 // 3 and m["fallbacks"] == m["solver_failures"]
    assert m["nonfinite_torques"] == 0
    assert DistributionStatus.FALLBACK.value == "fallback"
