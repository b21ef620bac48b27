"""Scenario sizes scaled to the robot's legs; the reach's double-support goal kept inside a
narrow stance sole."""

import numpy as np
import pinocchio as pin
import pytest

from qpforce import robots
from qpforce.robots.scaling import geometry_scale
from qpforce.scenarios import make_scenario


def test_model1_and_model2_are_the_reference_and_others_scale_with_their_legs():
    assert geometry_scale(robots.load("model1")) == 1.0
    assert geometry_scale(robots.load("model2")) == 1.0  # the same legs
    icub = robots.load("icub")
    data = icub.model.createData()
    q = pin.neutral(icub.model)
    pin.framesForwardKinematics(icub.model, data, q)
    hip = data.oMi[icub.model.getJointId("l_hip_pitch")].translation[2]
    sole = min(data.oMf[icub.frame_id(s)].translation[2]
               for s in icub.spec.contact_groups["left_foot"])
    model1 = robots.load("model1")
    d1 = model1.model.createData()
    pin.framesForwardKinematics(model1.model, d1, pin.neutral(model1.model))
    hip1 = d1.oMi[model1.model.getJointId(model1.spec.sagittal_chains["left_foot"][0])]
    sole1 = min(d1.oMf[model1.frame_id(s)].translation[2]
                for s in model1.spec.contact_groups["left_foot"])
    assert geometry_scale(icub) == pytest.approx((hip - sole) / (hip1.translation[2] - sole1))
    assert 0.6 < geometry_scale(icub) < 0.75


def test_unset_sizes_scale_and_set_ones_are_kept():
    icub, model1 = robots.load("icub"), robots.load("model1")
    scale = geometry_scale(icub)
    squat = make_scenario("squat")
    squat.initial_state(icub)
    assert squat.describe()["squat_amplitude_m"] == pytest.approx(0.04 * scale)
    assert squat.com_height_m == pytest.approx(icub.spec.nominal_com_height_m - 0.01 * scale)
    squat = make_scenario("squat", squat_amplitude_m=0.02)
    squat.initial_state(icub)
    assert squat.describe()["squat_amplitude_m"] == 0.02
    reach = make_scenario("reach")
    reach.initial_state(model1)
    assert reach.describe()["amplitude_m"] == [0.10, 0.05, 0.03]
    assert reach.describe()["lift_height_m"] == 0.06
    reach.initial_state(icub)
    assert reach.describe()["amplitude_m"] == pytest.approx([0.10 * scale, 0.05 * scale,
                                                             0.03 * scale])


@pytest.mark.parametrize("name", ["model1", "talos", "g1", "icub"])
def test_the_reach_shifts_into_the_stance_sole_before_single_support(name):
    """At the switch the CoM goal lies inside the stance sole by at least a quarter of its
    width (Model I's and TALOS's 0.7 of the way already do; G1's and iCub's would not)."""
    robot = robots.load(name)
    reach = make_scenario("reach")
    reach.initial_state(robot)
    ref = reach.reference(reach.switch_time_s - 1e-3)
    data = robot.model.createData()
    q = robots.standing_configuration(robot)
    pin.framesForwardKinematics(robot.model, data, q)
    sole_y = np.array([data.oMf[robot.frame_id(s)].translation[1]
                       for s in robot.spec.contact_groups["left_foot"]])
    depth = ref.com_position[1] - sole_y.min()  # the stance foot is the left one (+y)
    assert depth >= 0.25 * np.ptp(sole_y) - 1e-9
    if name in ("model1", "talos"):
        assert reach.describe()["double_support_fraction"] == 0.7
