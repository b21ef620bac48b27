"""The scenarios' registry: a name the CLI and a comparison can use, a factory to call."""

import numpy as np
import pytest

from qpforce import ConfigError
from qpforce.scenarios import base, make_scenario, register_scenario
from qpforce.scenarios.squat import SquatScenario


@pytest.fixture
def scratch_registry(monkeypatch):
    monkeypatch.setattr(base, "_REGISTRY", dict(base._REGISTRY))


@pytest.mark.parametrize("name", ["my/squat", "a,b", "", 3])
def test_a_name_the_cli_cannot_give_is_refused(scratch_registry, name):
    """'a,b' was registered but --scenarios splits it in two; 'my/squat' made the cell's
    result folder a nested one."""
    with pytest.raises(ConfigError, match="a scenario's name must be a non-empty string"):
        register_scenario(name, SquatScenario, "a user's")
    assert name not in base._REGISTRY


def test_a_factory_that_is_not_callable_is_refused(scratch_registry):
    with pytest.raises(ConfigError, match="the factory must be a callable"):
        register_scenario("mine", "squat", "a user's")
    register_scenario("my-squat", SquatScenario, "a user's")
    assert isinstance(make_scenario("my-squat", squat_amplitude_m=0.0), SquatScenario)


def test_a_ramp_longer_than_floating_point_squares_is_flat():
    """A table-lean whose lean takes 1.3e154 s (its start_s) raised OverflowError squaring
    the ramp for the second derivative: the ramp is flat (0, 0, 0) at t = 1 s, and a
    scenario made with it gives finite references."""
    from qpforce import robots
    from qpforce.scenarios import make_scenario
    from qpforce.scenarios.base import smoothstep

    assert smoothstep(1.0, 0.2, 1.3407807929942597e154) == (0.0, 0.0, 0.0)
    scenario = make_scenario("table-lean", start_s=1.3407807929942597e154)
    scenario.initial_state(robots.load(scenario.default_robot))
    assert np.all(np.isfinite(scenario.reference(1.0).com_position))
