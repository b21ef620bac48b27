"""Model II (31 joints, arms): the squat distributes the contact forces over the whole body."""

import numpy as np
import pytest

from qpforce import robots, simulate, solvers
from qpforce.analysis.metrics import compute_metrics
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


class _HandReachSquat:
    """The squat with Model II's left hand as a floating point (eq. 14) tracking a 0.5 Hz
    circle in front of the shoulder: a Fig. 4(b)-style set (feet contact, hand floating)."""

    def __init__(self):
        from qpforce.scenarios.squat import SquatScenario

        self.inner = SquatScenario(squat_amplitude_m=0.0, torso_pitch_amplitude_rad=0.0)
        self.name, self.default_duration_s = "hand-reach", 6.0

    def __getattr__(self, name):
        return getattr(self.inner, name)

    def initial_state(self, robot):
        import pinocchio as pin

        q, v = self.inner.initial_state(robot)
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, q)
        self.start = robot.group_centre(data, "left_hand")
        return q, v

    def target(self, t):
        from qpforce.scenarios.base import smoothstep

        s, ds, _ = smoothstep(t, 0.5, 1.0)
        w = 2 * np.pi * 0.5
        centre = self.start + np.array([0.15, 0.0, 0.15])
        circle = np.array([0.0, 0.08 * np.cos(w * t), 0.08 * np.sin(w * t)])
        dcircle = np.array([0.0, -0.08 * w * np.sin(w * t), 0.08 * w * np.cos(w * t)])
        return self.start + s * (centre + circle - self.start), \
            ds * (centre + circle - self.start) + s * dcircle

    def reference(self, t):
        from qpforce.control.floating import FloatingPointTarget
        from qpforce.control.gains import PDGains

        ref = self.inner.reference(t)
        pos, vel = self.target(t)
        ref.floating_points = (FloatingPointTarget("left_hand", pos, vel, PDGains(300.0, 20.0),
                                                   compensate_force=False),)
        return ref


def test_model2_hand_as_a_floating_point_tracks_while_balancing(model2):
    scenario = _HandReachSquat()
    log = simulate(model2, scenario, solvers.make("pinv"), 6.0)
    m = compute_metrics(log)
    assert not m["fell"]
    gi = log.groups.index("left_hand")
    sel = log["t"] >= 2.0
    err = log["floating_position"][sel, gi] - log["floating_reference"][sel, gi]
    assert np.sqrt(np.mean(err**2, axis=0)).max() < 0.03, np.sqrt(np.mean(err**2, axis=0))
    moved = np.ptp(log["floating_position"][sel, gi], axis=0)
    assert moved[1] > 0.1 and moved[2] > 0.1  # it really drew the circle
    assert m["com_rms_m"]["x"] < 0.02 and m["com_rms_m"]["y"] < 0.02


@pytest.mark.parametrize("sites", [("l_hand_fo",), ("l_hand_fo", "l_hand_bi"),
                                   ("l_hand_fo", "l_hand_fo", "l_hand_bi")])
def test_a_hand_without_an_area_is_a_model_error(sites):
    """A hand's contact group of one site, or of sites on a line, loaded (the feet need 3
    around their soles): a contact the hand turns about."""
    from dataclasses import replace

    from qpforce import ModelError
    from qpforce.robots.model2 import MODEL2
    from qpforce.robots.spec import RobotModel

    spec = replace(MODEL2, contact_groups={**MODEL2.contact_groups, "left_hand": sites})
    with pytest.raises(ModelError, match=f"the contact sites of left_hand \\({', '.join(sites)}"
                                         f"\\) span no area .* at least 3 corners"):
        RobotModel(spec)
    RobotModel(MODEL2)  # its 6 x 6 cm faces: 4 corners each
