"""The balance controller's tick: the desired wrench's inputs as a user may give them."""

import numpy as np
import pinocchio as pin
import pytest

from qpforce import solvers
from qpforce.control.balance import BalanceController, BalanceReference
from qpforce.control.state import RobotState
from qpforce.errors import ConfigError


def test_a_reference_of_lists_gives_the_same_torques(model1):
    """A user's scenario may give its reference vectors as lists or integers: the same
    torques as with float arrays; a vector of the wrong length is a typed error."""
    state = RobotState(pin.neutral(model1.model), np.zeros(model1.nv), 0.0)
    arrays = BalanceReference(com_position=np.array([0.0, 0.0, 0.7]),
                              com_velocity=np.array([0.0, 0.0, 0.1]),
                              torso_angular_velocity=np.array([0.0, 0.2, 0.0]))
    lists = BalanceReference(com_position=[0, 0, 0.7], com_velocity=[0, 0, 0.1],
                             torso_angular_velocity=[0, 0.2, 0])
    a = BalanceController(model1, solvers.make("pinv")).compute(state, arrays)
    b = BalanceController(model1, solvers.make("pinv")).compute(state, lists)
    assert np.all(np.isfinite(a)) and np.any(a != 0.0)
    assert np.array_equal(a, b)
    optional_none = BalanceReference(com_position=[0, 0, 0.7], com_velocity=[0, 0, 0.1],
                                     com_acceleration=None, torso_angular_velocity=[0, 0.2, 0])
    c = BalanceController(model1, solvers.make("pinv")).compute(state, optional_none)
    assert np.array_equal(a, c)  # None for an unused feed-forward: zero, as before
    for bad in ([0.0, 0.7], np.array([0.0, 0.7]), "up", np.zeros(4), None):
        with pytest.raises(ConfigError, match="com_position must be 3 numbers"):
            BalanceController(model1, solvers.make("pinv")).compute(
                state, BalanceReference(com_position=bad))
