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


def _squat_of_numbers(**config):
    """A user's factory that converts its settings itself, as plugins do."""
    return SquatScenario(**{k: float(v) for k, v in config.items()})


def test_a_factorys_own_value_error_is_a_config_error_naming_the_settings(scratch_registry):
    """A plugin's factory doing float("abc") stopped the command line with Python's
    ValueError and a traceback; it is a ConfigError naming the scenario, the settings given
    and the cause. The scenario's own typed errors pass as they are."""
    register_scenario("numbers", _squat_of_numbers, "a user's")
    with pytest.raises(ConfigError, match=r"scenario 'numbers' could not be built with "
                                          r"squat_amplitude_m='abc': ValueError: could not "
                                          r"convert string to float: 'abc'; give each setting") \
            as caught:
        make_scenario("numbers", squat_amplitude_m="abc")
    assert isinstance(caught.value.__cause__, ValueError)
    assert make_scenario("numbers", squat_amplitude_m="0.02").config.squat_amplitude_m == 0.02
    with pytest.raises(ConfigError, match="^SquatConfig.squat_frequency_hz must be a finite") \
            as caught:
        make_scenario("numbers", squat_frequency_hz=float("nan"))
    assert "could not be built" not in str(caught.value)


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


@pytest.mark.parametrize("config, setting", [("SquatConfig", "squat_frequency_hz"),
                                             ("SquatConfig", "torso_frequency_hz"),
                                             ("ReachConfig", "frequency_hz"),
                                             ("TableLeanConfig", "sway_frequency_hz")])
def test_a_config_refuses_a_frequency_its_reference_cannot_be_sampled_at(config, setting):
    """``SquatConfig(squat_frequency_hz=1e300)`` was made, and its reference's acceleration
    was -inf (only ``simulate`` refused it): the config refuses a frequency at or above the
    Nyquist frequency of the shipped robots' 1 ms tick, the check ``simulate`` repeats at
    its plant's step (one coarser than 1 ms refuses more); just below it is taken."""
    from qpforce.scenarios import reach, squat, table

    cls = getattr({"SquatConfig": squat, "ReachConfig": reach,
                   "TableLeanConfig": table}[config], config)
    for frequency in (1e300, 500.0):
        with pytest.raises(ConfigError, match=rf"{config}.{setting} = .* Hz is at or above "
                                              rf"the control rate's Nyquist frequency \(500 Hz"):
            cls(**{setting: frequency})
    made = cls(**{setting: 400.0})
    base.refuse_aliased_frequencies(made)
    with pytest.raises(ConfigError, match=r"Nyquist frequency \(250 Hz at 2 ms a tick\)"):
        base.refuse_aliased_frequencies(made, 2e-3)
