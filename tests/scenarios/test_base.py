"""The scenarios' registry: a name the CLI and a comparison can use, a factory to call."""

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
