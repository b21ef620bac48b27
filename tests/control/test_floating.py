"""Floating points (eq. 14): what a reference's targets may ask of the balance layer."""

import numpy as np
import pytest

from qpforce import solvers
from qpforce.control.balance import BalanceController, BalanceReference
from qpforce.control.floating import FloatingPointTarget
from qpforce.control.state import RobotState
from qpforce.errors import ConfigError
from qpforce.scenarios import make_scenario


def _standing(model1):
    q, v = make_scenario("squat").initial_state(model1)
    return RobotState(q, v, 0.0), BalanceController(model1, solvers.make("pinv"))


def test_two_targets_on_one_group_are_refused(model1):
    """Two targets on the right foot were both applied (their torques added, the PD's gain
    doubled) while the log kept one force; it is a ConfigError naming the group."""
    state, controller = _standing(model1)
    target = FloatingPointTarget("right_foot", np.array([0.0, -0.1, 0.05]))
    one = BalanceReference(com_position=np.array([0.0, 0.05, 0.79]),
                           support_groups=("left_foot",), floating_points=(target,))
    assert np.all(np.isfinite(controller.compute(state, one)))
    two = BalanceReference(com_position=np.array([0.0, 0.05, 0.79]),
                           support_groups=("left_foot",), floating_points=(target, target))
    with pytest.raises(ConfigError, match="floating_points gives right_foot more than once"):
        controller.compute(state, two)


@pytest.mark.parametrize("name", ["compensate_force", "compensate_moment"])
def test_compensation_switches_are_true_or_false(model1, name):
    """compensate_force="no" was taken as True (a string's truth); numpy's bools are bools."""
    state, controller = _standing(model1)

    def reference(value):
        target = FloatingPointTarget("right_foot", np.array([0.0, -0.1, 0.05]),
                                     rotation=np.eye(3), **{name: value})
        return BalanceReference(com_position=np.array([0.0, 0.05, 0.79]),
                                support_groups=("left_foot",), floating_points=(target,))

    plain = controller.compute(state, reference(False))
    np.testing.assert_array_equal(controller.compute(state, reference(np.False_)), plain)
    for bad in ("no", 0, None):
        with pytest.raises(ConfigError, match=f"{name} of 'right_foot' must be True or False"):
            controller.compute(state, reference(bad))
