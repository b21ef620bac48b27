"""The controller's kinematics: what it is built from."""

import pytest

from qpforce.control.kinematics import Kinematics
from qpforce.errors import ConfigError


@pytest.mark.parametrize("robot", ["model1", None])
def test_kinematics_of_something_else_than_a_robot_model_is_a_config_error(robot):
    """Kinematics("model1") was an AttributeError ('str' object has no attribute 'model')."""
    with pytest.raises(ConfigError, match="built from a RobotModel, e.g. "
                                          "qpforce.robots.load\\('model1'\\)"):
        Kinematics(robot)


def test_kinematics_of_a_robot_model_is_built(model1):
    assert Kinematics(model1).site_positions.shape == (len(model1.site_names), 3)
