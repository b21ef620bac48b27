"""Model II (31 joints, arms): the squat distributes the contact forces over the whole body."""

import numpy as np
import pytest

from qpforce import robots, simulate, solvers
from qpforce.metrics import compute_metrics
from qpforce.scenarios import make_scenario


@pytest.fixture(scope="module")
def model2():
    return robots.load("model2")


@pytest.mark.parametrize("distributor", ["pinv", "qp-pyramid/daqp"])
def test_model2_squat_meets_model1_bounds_with_arm_torques(model2, distributor):
    log = simulate(model2, make_scenario("squat"), solvers.make(distributor), 10.0)
    m = compute_metrics(log)
    assert not m["fell"]
    for axis in "xyz":
        assert m["com_rms_m"][axis] <= 0.015, m["com_rms_m"]
    assert m["torso_rms_rad"] <= 0.03
    assert m["zmp_inside_fraction"] == 1.0
    arm = [i for i, j in enumerate(model2.joint_names)
           if any(k in j for k in ("shoulder", "elbow", "wrist"))]
    # the arms get torques from -J_S^T f alone (no arm task): through the CoM Jacobian's arm
    # columns (their share of gravity compensation and of the CoM PD), Fig. 8
    arm_torque = np.abs(log["torques"][2000:, arm]).max(axis=0)
    assert arm_torque.max() > 1.0
    shoulder_pitch = [k for k, i in enumerate(arm) if "shoulder_pitch" in model2.joint_names[i]]
    assert np.all(arm_torque[shoulder_pitch] > 1.0)
